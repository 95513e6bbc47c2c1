//! A grasp log of your own (`afford learn`, `afford.learn`): a CSV with the header
//! `image,u,v[,yaw],success[,depth,camera]`, one grasp per row: the image file (relative to the
//! images folder), the pixel the hand reached, the hand's yaw (radians in [0, π), default 0),
//! 1 or 0, and where the channels or a turned hand need them the depth `.npy` and camera JSON
//! of the image. Each row becomes the descriptor [`afford_agent::Perception`] computes at that
//! pixel and yaw, as an explorer's trial does, with its outcome as one trial.
//!
//! A row whose image is missing or unreadable, whose pixel is outside its image, or whose
//! values are not numbers is refused naming the log's line.

use afford_agent::{FeatureParams, Perception};
use afford_env::Action;
use afford_learner::Dataset;
use anyhow::{Context, Result, anyhow, bail};
use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::path::Path;

use crate::io::depth_input;
use crate::session::images::read_rgb;

/// The columns a log must have; `yaw`, `depth` and `camera` are optional.
const REQUIRED: [&str; 4] = ["image", "u", "v", "success"];

/// A row's image and its depth files: rows of the same key are described on one view.
type ImageKey<'a> = (&'a str, Option<&'a (String, String)>);

/// One row of the log.
struct Row {
    line: u64,
    image: String,
    pixel: [u32; 2],
    yaw: f64,
    success: bool,
    depth: Option<(String, String)>,
}

/// The training set of the grasp log at `log`, its images in `images`, described through the
/// channels of `features`: one point per row, `(1, 0)` for a success, `(0, 1)` for a failure.
pub fn read(log: &Path, images: &Path, features: &FeatureParams) -> Result<Dataset> {
    let rows = read_rows(log)?;
    let mut data = Dataset::new(features.num_features());
    let all: Vec<usize> = (0..features.num_features()).collect();
    let mut perceptions: HashMap<(u32, u32), Perception> = HashMap::new();
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut group_of: HashMap<ImageKey, usize> = HashMap::new();
    for (i, row) in rows.iter().enumerate() {
        let group = *group_of
            .entry((row.image.as_str(), row.depth.as_ref()))
            .or_insert_with(|| {
                groups.push(Vec::new());
                groups.len() - 1
            });
        groups[group].push(i);
    }
    let mut descriptors: Vec<Option<Vec<f64>>> = vec![None; rows.len()];
    for members in &groups {
        let first = &rows[members[0]];
        let at = |row: &Row| format!("{}:{}", log.display(), row.line);
        let path = images.join(&first.image);
        if !path.is_file() {
            bail!("{}: image {}: no such file", at(first), path.display());
        }
        let (rgb, width, height) = read_rgb(&path).with_context(|| at(first))?;
        let depth = match &first.depth {
            Some((depth, camera)) => Some(
                depth_input::read(
                    &images.join(depth),
                    &images.join(camera),
                    width as usize,
                    height as usize,
                )
                .with_context(|| at(first))?,
            ),
            None => None,
        };
        for &i in members {
            let row = &rows[i];
            if row.pixel[0] >= width || row.pixel[1] >= height {
                bail!(
                    "{}: pixel ({}, {}) is outside the {width}×{height} image {}",
                    at(row),
                    row.pixel[0],
                    row.pixel[1],
                    row.image
                );
            }
        }
        let perception = match perceptions.entry((width, height)) {
            Entry::Occupied(known) => known.into_mut(),
            Entry::Vacant(slot) => slot.insert(Perception::new(width, height, features)?),
        };
        let depth_image = depth
            .as_ref()
            .map(|(depth, camera)| afford_agent::DepthImage { depth, camera });
        let view = perception
            .look_at(&rgb, depth_image)
            .with_context(|| at(first))?;
        let actions: Vec<Action> = members
            .iter()
            .map(|&i| Action::turned(rows[i].pixel, rows[i].yaw))
            .collect();
        let xs = perception
            .describe_at(&view, &actions, &all)
            .with_context(|| at(first))?;
        for (k, &i) in members.iter().enumerate() {
            descriptors[i] = Some(xs[k * all.len()..(k + 1) * all.len()].to_vec());
        }
    }
    for (row, x) in rows.iter().zip(descriptors) {
        let x = x.ok_or_else(|| anyhow!("{}:{}: not described", log.display(), row.line))?;
        let (s, u) = if row.success { (1.0, 0.0) } else { (0.0, 1.0) };
        data.push(&x, s, u)?;
    }
    Ok(data)
}

/// The rows of the log, each checked.
fn read_rows(log: &Path) -> Result<Vec<Row>> {
    let file = log.display();
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(log)
        .with_context(|| format!("{file}: cannot read"))?;
    let header = reader
        .headers()
        .with_context(|| format!("{file}: cannot read"))?
        .clone();
    let column = |name: &str| header.iter().position(|h| h == name);
    for name in REQUIRED {
        if column(name).is_none() {
            bail!(
                "{file}: no column '{name}' (the header is image,u,v[,yaw],success[,depth,camera])"
            );
        }
    }
    if column("depth").is_some() != column("camera").is_some() {
        bail!("{file}: the columns depth and camera go together");
    }
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.with_context(|| format!("{file}: cannot read"))?;
        let line = record.position().map_or(0, |p| p.line());
        let at = format!("{file}:{line}");
        let field = |name: &str| column(name).and_then(|i| record.get(i)).unwrap_or("");
        let pixel = |name: &str| -> Result<u32> {
            field(name)
                .parse()
                .map_err(|_| anyhow!("{at}: {name} '{}' is not a pixel index", field(name)))
        };
        let yaw = match field("yaw") {
            "" => 0.0,
            text => text
                .parse::<f64>()
                .ok()
                .filter(|y| (0.0..std::f64::consts::PI).contains(y))
                .ok_or_else(|| anyhow!("{at}: yaw '{text}' is not radians in [0, π)"))?,
        };
        let success = match field("success") {
            "1" => true,
            "0" => false,
            other => bail!("{at}: success '{other}' is not 1 or 0"),
        };
        let depth = match (field("depth"), field("camera")) {
            ("", "") => None,
            (depth, camera) if !depth.is_empty() && !camera.is_empty() => {
                Some((depth.to_string(), camera.to_string()))
            }
            _ => bail!("{at}: a depth needs its camera, and a camera its depth"),
        };
        let image = field("image");
        if image.is_empty() {
            bail!("{at}: no image");
        }
        rows.push(Row {
            line,
            image: image.to_string(),
            pixel: [pixel("u")?, pixel("v")?],
            yaw,
            success,
            depth,
        });
    }
    if rows.is_empty() {
        bail!("{file}: no grasps");
    }
    Ok(rows)
}
