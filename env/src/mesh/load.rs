//! Reading a mesh file into raw positions and triangles: Wavefront OBJ through `tobj`
//! (triangulated, every object of the file together, with the diffuse colour `Kd` of each
//! triangle's material from the `.mtl` libraries it names, relative to the OBJ's folder),
//! binary or ASCII STL through `stl_io`, chosen by the file's extension. Nothing is checked
//! here beyond what each parser checks, except that OBJ vertices are finite, which is found
//! here so the error can name the line, and that every named material library can be read.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use super::error;
use crate::error::EnvError;

/// A mesh as its file gives it, in the file's units.
#[derive(Debug, Clone)]
pub(crate) struct RawMesh {
    pub(crate) positions: Vec<[f64; 3]>,
    pub(crate) triangles: Vec<[u32; 3]>,
    /// Per triangle, its material's diffuse colour where it has one; empty when no triangle
    /// has a material with a `Kd`.
    pub(crate) colours: Vec<Option<[u8; 3]>>,
}

/// The material libraries (`mtllib`) an OBJ file's `bytes` name, as paths beside `file`; none
/// for other formats or for bytes that are not text.
pub(crate) fn material_libraries(file: &Path, bytes: &[u8]) -> Vec<PathBuf> {
    let is_obj = file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    let (true, Ok(text)) = (is_obj, std::str::from_utf8(bytes)) else {
        return Vec::new();
    };
    let folder = file.parent().unwrap_or(Path::new(""));
    text.lines()
        .filter_map(|line| line.trim_start().strip_prefix("mtllib"))
        .filter(|rest| rest.starts_with(char::is_whitespace))
        .map(|rest| folder.join(rest.trim()))
        .collect()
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
    let libraries = material_libraries(file, bytes);
    for library in &libraries {
        let text = crate::files::read(library).map_err(|e| {
            let problem = format!("material library {}: cannot read: {e}", library.display());
            error(file, None, problem)
        })?;
        tobj::load_mtl_buf(&mut Cursor::new(text)).map_err(|e| {
            let problem = format!(
                "material library {}: not an MTL file: {e}",
                library.display()
            );
            error(file, None, problem)
        })?;
    }
    let folder = file.parent().unwrap_or(Path::new("")).to_path_buf();
    let (models, materials) = tobj::load_obj_buf(&mut Cursor::new(bytes), &options, |name| {
        let text =
            crate::files::read(&folder.join(name)).map_err(|_| tobj::LoadError::OpenFileFailed)?;
        tobj::load_mtl_buf(&mut Cursor::new(text))
    })
    .map_err(|e| error(file, None, format!("not a Wavefront OBJ file: {e}")))?;
    let materials = materials.unwrap_or_default();
    let diffuse = |id: Option<usize>| {
        let kd = id.and_then(|i| materials.get(i)).and_then(|m| m.diffuse)?;
        Some(kd.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8))
    };
    let mut mesh = RawMesh {
        positions: Vec::new(),
        triangles: Vec::new(),
        colours: Vec::new(),
    };
    for model in models {
        let colour = diffuse(model.mesh.material_id);
        mesh.colours
            .extend(std::iter::repeat_n(colour, model.mesh.indices.len() / 3));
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
    if mesh.colours.iter().all(Option::is_none) {
        mesh.colours.clear();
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
        colours: Vec::new(),
    })
}
