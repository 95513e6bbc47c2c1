//! The input files a catalogue file makes a world read, for shipping them to where the disk
//! is not (see [`crate::ship`]).

use std::path::{Path, PathBuf};

use super::{Catalogue, Geometry};
use crate::error::EnvError;
use crate::files::read;
use crate::mesh::load::material_libraries;

/// The files the catalogue file `catalogue` makes a world read: itself, each mesh of its
/// objects and the material libraries each mesh names (those that exist), once each, in
/// that order.
pub fn input_files(catalogue: &Path) -> Result<Vec<PathBuf>, EnvError> {
    let mut files = vec![catalogue.to_path_buf()];
    for object in Catalogue::load_file(catalogue)? {
        for part in &object.parts {
            let Geometry::Mesh(mesh) = &part.geometry else {
                continue;
            };
            let bytes = read(&mesh.file).map_err(|e| EnvError::InvalidMesh {
                file: mesh.file.display().to_string(),
                line: None,
                problem: format!("cannot read the file: {e}"),
            })?;
            let libraries = material_libraries(&mesh.file, &bytes);
            for file in std::iter::once(mesh.file.clone()).chain(libraries) {
                if !files.contains(&file) && (file == mesh.file || read(&file).is_ok()) {
                    files.push(file);
                }
            }
        }
    }
    Ok(files)
}
