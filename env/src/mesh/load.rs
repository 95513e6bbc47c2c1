//! Reading a mesh file into raw positions and triangles: Wavefront OBJ through `tobj`
//! (triangulated, every object of the file together), binary or ASCII STL through `stl_io`,
//! chosen by the file's extension. Nothing is checked here beyond what each parser checks,
//! except that OBJ vertices are finite, which is found here so the error can name the line.

use std::io::Cursor;
use std::path::Path;

use super::error;
use crate::error::EnvError;

/// A mesh as its file gives it, in the file's units.
#[derive(Debug, Clone)]
pub(crate) struct RawMesh {
    pub(crate) positions: Vec<[f64; 3]>,
    pub(crate) triangles: Vec<[u32; 3]>,
}

/// The raw mesh in `bytes`, the contents of `file`.
pub(crate) fn read(file: &Path, bytes: &[u8]) -> Result<RawMesh, EnvError> {
    if bytes.is_empty() {
        return Err(error(file, None, "the file is empty"));
    }
    let extension = file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("obj") => read_obj(file, bytes),
        Some("stl") => read_stl(file, bytes),
        _ => Err(error(
            file,
            None,
            "unknown mesh format: the file name must end in .obj or .stl",
        )),
    }
}

fn read_obj(file: &Path, bytes: &[u8]) -> Result<RawMesh, EnvError> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| error(file, None, format!("not a text (OBJ) file: {e}")))?;
    check_obj_vertices(file, text)?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj_buf(&mut Cursor::new(bytes), &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| error(file, None, format!("not a Wavefront OBJ file: {e}")))?;
    let mut mesh = RawMesh {
        positions: Vec::new(),
        triangles: Vec::new(),
    };
    for model in models {
        let base = mesh.positions.len() as u32;
        mesh.positions.extend(
            model
                .mesh
                .positions
                .chunks_exact(3)
                .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]),
        );
        mesh.triangles.extend(
            model
                .mesh
                .indices
                .chunks_exact(3)
                .map(|t| [base + t[0], base + t[1], base + t[2]]),
        );
    }
    Ok(mesh)
}

/// An error naming the line of the first OBJ vertex (`v x y z`) with a coordinate that is not
/// a finite number.
fn check_obj_vertices(file: &Path, text: &str) -> Result<(), EnvError> {
    for (number, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() != Some("v") {
            continue;
        }
        for word in words.take(3) {
            if !word.parse::<f64>().is_ok_and(f64::is_finite) {
                return Err(error(
                    file,
                    Some(number + 1),
                    format!("vertex coordinate `{word}` is not a finite number"),
                ));
            }
        }
    }
    Ok(())
}

fn read_stl(file: &Path, bytes: &[u8]) -> Result<RawMesh, EnvError> {
    let stl = stl_io::read_stl(&mut Cursor::new(bytes))
        .map_err(|e| error(file, None, format!("not an STL file: {e}")))?;
    let positions: Vec<[f64; 3]> = stl
        .vertices
        .iter()
        .map(|v| [v[0] as f64, v[1] as f64, v[2] as f64])
        .collect();
    let triangles = stl
        .faces
        .iter()
        .map(|f| f.vertices.map(|i| i as u32))
        .collect();
    Ok(RawMesh {
        positions,
        triangles,
    })
}
