//! One frame from any supported file: the voxel (or point) coordinates, in input order.

use crate::mesh::{Fill, Mesh, Voxelised};
use crate::{Error, ParseError, binvox, npy, obj, off, ply, read_file, text};
use std::path::Path;

/// The file formats, chosen by extension (case-insensitive).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `.npy` `(N, 3)` coordinates.
    NpyPoints,
    /// `.npy` 3-D occupancy grid (bool or uint8).
    NpyGrid,
    /// `.xyz`, `.txt`, `.csv`.
    Text,
    /// `.ply` without faces.
    PlyPoints,
    /// `.ply` with faces.
    PlyMesh,
    /// `.binvox`.
    Binvox,
    /// `.obj`.
    Obj,
    /// `.off`.
    Off,
}

impl Format {
    /// The name written by `protseg info`.
    pub fn name(self) -> &'static str {
        match self {
            Format::NpyPoints => "npy",
            Format::NpyGrid => "npy-grid",
            Format::Text => "text",
            Format::PlyPoints => "ply",
            Format::PlyMesh => "ply-mesh",
            Format::Binvox => "binvox",
            Format::Obj => "obj",
            Format::Off => "off",
        }
    }

    /// Whether the format is a triangle mesh (voxelised on reading).
    pub fn is_mesh(self) -> bool {
        matches!(self, Format::PlyMesh | Format::Obj | Format::Off)
    }
}

/// The file extensions that hold frames.
pub const EXTENSIONS: [&str; 8] = ["npy", "xyz", "txt", "csv", "ply", "binvox", "obj", "off"];

/// The lower-cased extension of `path`, if it is one of [`EXTENSIONS`].
pub fn frame_extension(path: &Path) -> Option<String> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    EXTENSIONS.contains(&ext.as_str()).then_some(ext)
}

/// How to read a frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReadOptions {
    /// Voxel size for meshes (required to read one).
    pub voxel_size: Option<f64>,
    /// Solid or surface voxelisation of meshes.
    pub fill: Fill,
}

/// A mesh frame's extra information.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFrame {
    /// The mesh as read.
    pub mesh: Mesh,
    /// Its voxelisation (the frame's points are the centres of `voxels.cells`).
    pub voxels: Voxelised,
}

/// One frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The points in input units and input order: the coordinates as stored, the cell indices
    /// of an `.npy` grid, the world centres of binvox cells, the centres of a mesh's voxels.
    pub points: Vec<[f64; 3]>,
    /// The format the frame was read from.
    pub format: Format,
    /// Whether every coordinate is an integer (a voxel grid in cell units).
    pub integer: bool,
    /// The grid size, for grid formats.
    pub grid: Option<[usize; 3]>,
    /// The mesh and its voxelisation, for mesh formats.
    pub mesh: Option<MeshFrame>,
}

impl Frame {
    /// The bounding box `(min, max)` of the points.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &self.points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    }
}

/// Reads the mesh in an `.obj`, `.off` or `.ply` file.
pub fn read_mesh(path: &Path) -> Result<Mesh, Error> {
    let bytes = read_file(path)?;
    let ext = frame_extension(path).unwrap_or_default();
    let mesh = match ext.as_str() {
        "obj" => obj::parse(&bytes),
        "off" => off::parse(&bytes),
        "ply" => ply::parse(&bytes).map(|p| Mesh {
            vertices: p.vertices,
            triangles: p.triangles,
        }),
        _ => {
            return Err(Error::content(
                path,
                "not a mesh file (expected .obj, .off or .ply)",
            ));
        }
    }
    .map_err(|e| e.in_file(path))?;
    mesh.validate(path)?;
    Ok(mesh)
}

/// What a frame file holds: points (or voxels of a mesh), or a mesh not voxelised.
#[derive(Debug, Clone, PartialEq)]
pub enum Contents {
    /// A frame.
    Frame(Frame),
    /// A mesh, read without a voxel size.
    Mesh(Mesh, Format),
}

/// Reads one frame. Meshes are voxelised at `options.voxel_size`.
///
/// Errors: unknown extension, unreadable or malformed file (naming the byte offset or line),
/// non-finite coordinates, no points, a mesh without a voxel size.
pub fn read_frame(path: &Path, options: &ReadOptions) -> Result<Frame, Error> {
    match read_contents(path, options)? {
        Contents::Frame(frame) => Ok(frame),
        Contents::Mesh(..) => Err(Error::content(
            path,
            "a mesh is voxelised on reading: give its voxel size (--voxel-size)",
        )),
    }
}

/// Reads a frame file; a mesh is voxelised when `options.voxel_size` is given and returned as
/// it is otherwise.
pub fn read_contents(path: &Path, options: &ReadOptions) -> Result<Contents, Error> {
    let ext = frame_extension(path).ok_or_else(|| {
        Error::content(
            path,
            format!(
                "unknown frame format (expected one of .{})",
                EXTENSIONS.join(", .")
            ),
        )
    })?;
    let bytes = read_file(path)?;
    let parsed = |r: Result<Vec<[f64; 3]>, ParseError>| r.map_err(|e| e.in_file(path));
    let frame = match ext.as_str() {
        "npy" => {
            let array = npy::decode(&bytes).map_err(|e| ParseError::from(e).in_file(path))?;
            match array.shape.as_slice() {
                [_, 3] => points_frame(
                    array
                        .data
                        .chunks_exact(3)
                        .map(|c| [c[0], c[1], c[2]])
                        .collect(),
                    Format::NpyPoints,
                ),
                [nx, ny, nz] if matches!(array.dtype, npy::Dtype::Bool | npy::Dtype::U8) => {
                    let (nx, ny, nz) = (*nx, *ny, *nz);
                    let mut points = Vec::new();
                    for (i, &v) in array.data.iter().enumerate() {
                        if v != 0.0 {
                            points.push([
                                (i / (ny * nz)) as f64,
                                ((i / nz) % ny) as f64,
                                (i % nz) as f64,
                            ]);
                        }
                    }
                    Frame {
                        grid: Some([nx, ny, nz]),
                        ..points_frame(points, Format::NpyGrid)
                    }
                }
                shape => {
                    return Err(Error::content(
                        path,
                        format!(
                            "expected an (N, 3) array of coordinates or a 3-D bool/uint8 occupancy grid, found shape {shape:?} of {:?}",
                            array.dtype
                        ),
                    ));
                }
            }
        }
        "xyz" | "txt" | "csv" => points_frame(parsed(text::parse_points(&bytes))?, Format::Text),
        "binvox" => {
            let grid = binvox::parse(&bytes).map_err(|e| e.in_file(path))?;
            let points = grid.cells.iter().map(|&c| grid.centre(c)).collect();
            Frame {
                grid: Some(grid.dims),
                integer: false,
                ..points_frame(points, Format::Binvox)
            }
        }
        "ply" => {
            let p = ply::parse(&bytes).map_err(|e| e.in_file(path))?;
            if !p.has_faces {
                points_frame(p.vertices, Format::PlyPoints)
            } else {
                let mesh = Mesh {
                    vertices: p.vertices,
                    triangles: p.triangles,
                };
                return mesh_contents(path, mesh, Format::PlyMesh, options);
            }
        }
        "obj" => {
            let mesh = obj::parse(&bytes).map_err(|e| e.in_file(path))?;
            return mesh_contents(path, mesh, Format::Obj, options);
        }
        "off" => {
            let mesh = off::parse(&bytes).map_err(|e| e.in_file(path))?;
            return mesh_contents(path, mesh, Format::Off, options);
        }
        _ => unreachable!("extension checked above"),
    };
    if let Some(i) = frame
        .points
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return Err(Error::content(
            path,
            format!("point {i} has a non-finite coordinate"),
        ));
    }
    if frame.points.is_empty() {
        return Err(Error::content(path, "the frame holds no points"));
    }
    Ok(Contents::Frame(frame))
}

fn points_frame(points: Vec<[f64; 3]>, format: Format) -> Frame {
    let integer = points.iter().all(|p| p.iter().all(|c| c.fract() == 0.0));
    Frame {
        points,
        format,
        integer,
        grid: None,
        mesh: None,
    }
}

fn mesh_contents(
    path: &Path,
    mesh: Mesh,
    format: Format,
    options: &ReadOptions,
) -> Result<Contents, Error> {
    mesh.validate(path)?;
    let Some(pitch) = options.voxel_size else {
        return Ok(Contents::Mesh(mesh, format));
    };
    let voxels = mesh.voxelise(pitch, options.fill, path)?;
    let points = voxels
        .cells
        .iter()
        .map(|c| c.map(|v| v as f64 * pitch))
        .collect();
    Ok(Contents::Frame(Frame {
        points,
        format,
        integer: false,
        grid: None,
        mesh: Some(MeshFrame { mesh, voxels }),
    }))
}
