//! `cargo xtask io-samples DIR`: files written by protseg's writers, for other tools to read
//! back (`scripts/check_written.py`), with `expected.json` describing what was written.

use anyhow::{Context, Result};
use protseg_body::{Spec, generate};
use protseg_voxel::{npy, write};
use serde_json::json;
use std::path::Path;

pub fn run(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut spec = Spec::new("walk");
    spec.height = 48;
    spec.frames = Some(1);
    let seq = generate(&spec)?;
    let frame = &seq.frames[0];
    let pitch = seq.manifest.voxel_size;
    let points: Vec<[f64; 3]> = frame
        .points
        .iter()
        .map(|c| c.map(|v| v as f64 * pitch))
        .collect();
    write::labels_npy(&dir.join("labels.npy"), &frame.truth)?;
    write::points_npy(&dir.join("points.npy"), &points)?;
    write::points_csv(&dir.join("points.csv"), &points, Some(&frame.truth))?;
    write::labelled_ply(&dir.join("labelled.ply"), &points, &frame.truth)?;
    write::cells_binvox(&dir.join("cells.binvox"), &frame.points, pitch)?;
    npy::write_points(&dir.join("cells.npy"), &frame.points)?;
    // The stick model of the ground truth, its ellipsoids as meshes.
    let model = protseg_model::Model::recover(&points, &frame.truth, pitch)?;
    let meshes: Vec<_> = model
        .parts
        .iter()
        .map(|p| {
            let colour = protseg_voxel::palette::colour(p.id as i32);
            (format!("cluster_{}", p.id), colour, p.ellipsoid.mesh(2))
        })
        .collect();
    write::meshes_obj(&dir.join("ellipsoids.obj"), &meshes)?;
    write::meshes_ply(&dir.join("ellipsoids.ply"), &meshes)?;
    let ellipsoids: Vec<_> = model
        .parts
        .iter()
        .zip(&meshes)
        .map(|(p, (name, colour, mesh))| {
            json!({
                "name": name,
                "colour": colour,
                "centre": p.ellipsoid.centre,
                "axes": p.ellipsoid.axes,
                "semi_axes": p.ellipsoid.semi_axes,
                "vertices": mesh.vertices.len(),
                "triangles": mesh.triangles.len(),
            })
        })
        .collect();
    let palette: Vec<_> = (0..24).map(protseg_voxel::palette::colour).collect();
    let expected = json!({
        "points": points,
        "labels": frame.truth,
        "cells": frame.points,
        "pitch": pitch,
        "palette": palette,
        "unassigned": protseg_voxel::palette::UNASSIGNED,
        "ellipsoids": ellipsoids,
    });
    std::fs::write(dir.join("expected.json"), serde_json::to_vec(&expected)?)?;
    println!("wrote samples of every writer to {}", dir.display());
    Ok(())
}
