//! Frames for ParaView: VTK XML unstructured grids (`.vtu`, ASCII) for
//! particles, bonds and walls, and a `.pvd` collection that strings the frames
//! together in time.
//!
//! ASCII is chosen over binary so that files can be inspected and compared
//! with ordinary text tools; every number is written in a form that parses
//! back to the identical `f64`.
//!
//! Per-item arrays in the frame structs follow one rule: an array is either as
//! long as the items it describes or empty, and an empty array is simply not
//! written. That keeps callers free to export only what they have.

use super::{io_error, Exact, OutputError, Result};
use glam::DVec3;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Component, Path, PathBuf};

/// VTK cell type codes used here.
const VTK_VERTEX: u8 = 1;
const VTK_LINE: u8 = 3;
const VTK_POLYGON: u8 = 7;
const VTK_QUAD: u8 = 9;

/// The particles of one frame, one entry per particle in every non-empty array.
#[derive(Debug, Clone, Copy, Default)]
pub struct ParticleFrame<'a> {
    pub positions: &'a [DVec3],
    pub radii: &'a [f64],
    pub velocities: &'a [DVec3],
    pub angular_velocities: &'a [DVec3],
    pub materials: &'a [u32],
    /// Stable particle ids; when empty the index in the arrays is written, so
    /// ParaView can still label and select particles.
    pub ids: &'a [u32],
    /// Further named per-particle scalars (coordination number, energy, …).
    pub scalars: &'a [(&'a str, &'a [f64])],
}

/// The bonds of one frame. Points are the particle positions, so bond `k`
/// is a line between `positions[pairs[k].0]` and `positions[pairs[k].1]`.
#[derive(Debug, Clone, Copy, Default)]
pub struct BondFrame<'a> {
    pub positions: &'a [DVec3],
    pub pairs: &'a [(u32, u32)],
    /// Whether the bond still holds; written as 0/1 so it can be thresholded.
    pub intact: &'a [bool],
    /// Bond class (e.g. which material pair it joins).
    pub class: &'a [u32],
    /// Which bond model governs the bond.
    pub model: &'a [u32],
    /// Magnitude of the bond force, N.
    pub force: &'a [f64],
}

/// Geometry of a wall as drawn; walls that are infinite in the solver are
/// drawn with a finite extent chosen by the caller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WallShape {
    /// A flat disk around `center`, facing `normal`.
    Disk {
        center: DVec3,
        normal: DVec3,
        radius: f64,
    },
    /// A flat square around `center`, facing `normal`, with sides `2 * half_size`.
    /// For a normal along a coordinate axis the sides are parallel to the
    /// other two axes.
    Square {
        center: DVec3,
        normal: DVec3,
        half_size: f64,
    },
    /// The side surface of a cylinder whose bottom circle is centred on
    /// `base` and which extends `height` along `axis`.
    Cylinder {
        base: DVec3,
        axis: DVec3,
        radius: f64,
        height: f64,
    },
}

/// A wall to draw, with the id written as cell data `wall_id`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    pub id: u32,
    pub shape: WallShape,
}

/// Writes particles as vertices, with their attributes as point data.
pub fn write_particles(path: impl AsRef<Path>, frame: &ParticleFrame) -> Result<()> {
    let n = frame.positions.len();
    let mut point_data = vec![
        Array::optional_f64("radius", frame.radii, n)?,
        Array::optional_vec3("velocity", frame.velocities, n)?,
        Array::optional_vec3("angular_velocity", frame.angular_velocities, n)?,
        Array::optional_i32("material", frame.materials, n)?,
    ];
    point_data.push(if frame.ids.is_empty() {
        Some(Array::i32("id", index_ids(n)?))
    } else {
        Array::optional_i32("id", frame.ids, n)?
    });
    for (name, values) in frame.scalars {
        point_data.push(Array::optional_f64(name, values, n)?);
    }
    let cells = Cells {
        connectivity: (0..n as u64).collect(),
        offsets: (1..=n as u64).collect(),
        types: vec![VTK_VERTEX; n],
    };
    let grid = Grid {
        points: frame.positions,
        cells: &cells,
        point_data: &flatten(point_data),
        cell_data: &[],
    };
    write_grid(path.as_ref(), &grid)
}

/// Writes bonds as line cells between particle positions, with their state
/// as cell data.
pub fn write_bonds(path: impl AsRef<Path>, frame: &BondFrame) -> Result<()> {
    let n = frame.pairs.len();
    let points = frame.positions.len();
    let mut connectivity = Vec::with_capacity(2 * n);
    for (k, &(a, b)) in frame.pairs.iter().enumerate() {
        if a as usize >= points || b as usize >= points {
            return Err(OutputError::Invalid(format!(
                "bond {k} joins particles {a} and {b}, but there are only {points}"
            )));
        }
        connectivity.extend([a as u64, b as u64]);
    }
    let intact: Vec<i32> = frame.intact.iter().map(|&b| b as i32).collect();
    let cell_data = vec![
        Array::optional_i32_owned("intact", intact, n)?,
        Array::optional_i32("class", frame.class, n)?,
        Array::optional_i32("model", frame.model, n)?,
        Array::optional_f64("force", frame.force, n)?,
    ];
    let cells = Cells {
        connectivity,
        offsets: (1..=n as u64).map(|k| 2 * k).collect(),
        types: vec![VTK_LINE; n],
    };
    let grid = Grid {
        points: frame.positions,
        cells: &cells,
        point_data: &[],
        cell_data: &flatten(cell_data),
    };
    write_grid(path.as_ref(), &grid)
}

/// Writes walls as polygons (disks, squares) and quad strips (cylinder
/// sides); `segments` sets how many straight pieces approximate a circle.
pub fn write_walls(path: impl AsRef<Path>, walls: &[Wall], segments: usize) -> Result<()> {
    if segments < 3 {
        return Err(OutputError::Invalid(format!(
            "a circle needs at least 3 segments, got {segments}"
        )));
    }
    let mut mesh = WallMesh::default();
    for wall in walls {
        mesh.add(wall, segments)?;
    }
    let ids = mesh
        .wall_ids
        .iter()
        .map(|&id| to_i32("wall_id", id))
        .collect::<Result<_>>()?;
    let grid = Grid {
        points: &mesh.points,
        cells: &mesh.cells,
        point_data: &[],
        cell_data: &[Array::i32("wall_id", ids)],
    };
    write_grid(path.as_ref(), &grid)
}

/// One `<DataSet>` line of a `.pvd` collection.
#[derive(Debug, Clone, PartialEq)]
pub struct PvdEntry {
    pub time: f64,
    pub group: String,
    pub part: u32,
    /// Path as written into the collection, relative to its folder when possible.
    pub file: String,
}

/// A `.pvd` collection that is rewritten after every frame, so a run can be
/// watched in ParaView while it is going and a crash leaves a usable index.
#[derive(Debug, Clone)]
pub struct PvdSeries {
    path: PathBuf,
    entries: Vec<PvdEntry>,
}

impl PvdSeries {
    /// A series that will be written to `path` (conventionally `*.pvd`).
    pub fn new(path: impl Into<PathBuf>) -> Self {
        PvdSeries {
            path: path.into(),
            entries: Vec::new(),
        }
    }

    /// The collection `write` left at `path`, read back for a run that goes on (empty if there is
    /// none).
    pub fn read(path: impl Into<PathBuf>) -> Result<Self> {
        let path = path.into();
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(PvdSeries::new(path)),
            Err(e) => return Err(io_error(&path)(e)),
        };
        let mut entries = Vec::new();
        for (k, line) in text.lines().enumerate() {
            if !line.trim_start().starts_with("<DataSet") {
                continue;
            }
            let bad = |message: String| OutputError::Parse {
                path: path.clone(),
                line: k + 1,
                message,
            };
            let field = |name: &str| {
                let key = format!(" {name}=\"");
                let start = line.find(&key).map(|at| at + key.len());
                let value = start.and_then(|at| line[at..].find('"').map(|len| &line[at..at + len]));
                value
                    .map(unescape)
                    .ok_or_else(|| bad(format!("a DataSet without `{name}`")))
            };
            let number = |name: &str| bad(format!("`{name}` is not a number"));
            entries.push(PvdEntry {
                time: field("timestep")?.parse().map_err(|_| number("timestep"))?,
                group: field("group")?,
                part: field("part")?.parse().map_err(|_| number("part"))?,
                file: field("file")?,
            });
        }
        Ok(PvdSeries { path, entries })
    }

    /// Where the collection is written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Entries recorded so far.
    pub fn entries(&self) -> &[PvdEntry] {
        &self.entries
    }

    /// Records one file without rewriting the index.
    pub fn push(&mut self, time: f64, group: &str, part: u32, file: impl AsRef<Path>) -> Result<()> {
        if !time.is_finite() {
            return Err(OutputError::Invalid(format!("frame time {time} is not finite")));
        }
        let file = self.relative_name(file.as_ref());
        self.entries.push(PvdEntry {
            time,
            group: group.to_string(),
            part,
            file,
        });
        Ok(())
    }

    /// Records the files of one frame as parts 0, 1, … of the same time and
    /// rewrites the index. Keeping a fixed order (for example particles,
    /// bonds, walls) makes each part a stable block in ParaView.
    pub fn add_frame<P: AsRef<Path>>(&mut self, time: f64, files: &[P]) -> Result<()> {
        for (part, file) in files.iter().enumerate() {
            self.push(time, "", part as u32, file)?;
        }
        self.write()
    }

    /// Writes the index. It goes to a temporary file first and is then
    /// renamed, so a reader never sees a half-written collection.
    pub fn write(&self) -> Result<()> {
        let mut text = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for e in &self.entries {
            text.push_str(&format!(
                "    <DataSet timestep=\"{}\" group=\"{}\" part=\"{}\" file=\"{}\"/>\n",
                Exact(e.time),
                escape(&e.group),
                e.part,
                escape(&e.file)
            ));
        }
        text.push_str("  </Collection>\n</VTKFile>\n");
        let mut temporary = self.path.clone().into_os_string();
        temporary.push(".partial");
        let temporary = PathBuf::from(temporary);
        std::fs::write(&temporary, text).map_err(io_error(&temporary))?;
        std::fs::rename(&temporary, &self.path).map_err(io_error(&self.path))
    }

    /// ParaView resolves relative names against the collection's folder, so
    /// names are stored that way when the file lies inside it; this keeps an
    /// output folder relocatable.
    fn relative_name(&self, file: &Path) -> String {
        let folder = self.path.parent().unwrap_or(Path::new(""));
        let shown = match file.strip_prefix(folder) {
            Ok(inner) if !folder.as_os_str().is_empty() => inner,
            _ => file,
        };
        let parts: Vec<String> = shown
            .components()
            .map(|c| match c {
                Component::RootDir => String::new(),
                other => other.as_os_str().to_string_lossy().into_owned(),
            })
            .collect();
        parts.join("/")
    }
}

/// Writes numbered particle, bond and wall files into one folder and keeps a
/// `.pvd` collection of them up to date.
#[derive(Debug)]
pub struct VtkSeries {
    folder: PathBuf,
    stem: String,
    pvd: PvdSeries,
    frames: usize,
    /// Pieces per circle when drawing disks and cylinders.
    pub wall_segments: usize,
}

impl VtkSeries {
    /// Files go to `folder` (created if needed) as `<stem>_particles_000000.vtu`
    /// and so on, indexed by `<stem>.pvd`.
    pub fn new(folder: impl Into<PathBuf>, stem: &str) -> Result<Self> {
        let folder = folder.into();
        std::fs::create_dir_all(&folder).map_err(io_error(&folder))?;
        let pvd = PvdSeries::new(folder.join(format!("{stem}.pvd")));
        Ok(VtkSeries {
            folder,
            stem: stem.to_string(),
            pvd,
            frames: 0,
            wall_segments: 48,
        })
    }

    /// The series of a run that goes on from a checkpoint taken at simulated time `until`: the
    /// frames its index lists up to that time are kept, later ones (written after the checkpoint,
    /// before the run stopped) are dropped, and numbering goes on after the last one kept.
    pub fn resume(folder: impl Into<PathBuf>, stem: &str, until: f64) -> Result<Self> {
        let mut series = Self::new(folder, stem)?;
        let mut pvd = PvdSeries::read(series.pvd.path().to_path_buf())?;
        pvd.entries.retain(|e| e.time <= until);
        series.frames = pvd
            .entries
            .iter()
            .filter_map(|e| frame_number(&e.file))
            .max()
            .map_or(0, |n| n + 1);
        series.pvd = pvd;
        Ok(series)
    }

    /// Frames written so far (kept ones of a resumed series included).
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The collection being maintained.
    pub fn pvd(&self) -> &PvdSeries {
        &self.pvd
    }

    /// Writes one frame and updates the collection; returns the files written.
    /// Particles are always part 0, bonds part 1 and walls part 2, whether or
    /// not the optional pieces are present in a given frame.
    pub fn write_frame(
        &mut self,
        time: f64,
        particles: &ParticleFrame,
        bonds: Option<&BondFrame>,
        walls: &[Wall],
    ) -> Result<Vec<PathBuf>> {
        let mut written = Vec::new();
        let file = self.frame_file("particles");
        write_particles(&file, particles)?;
        self.pvd.push(time, "", 0, &file)?;
        written.push(file);
        if let Some(bonds) = bonds {
            let file = self.frame_file("bonds");
            write_bonds(&file, bonds)?;
            self.pvd.push(time, "", 1, &file)?;
            written.push(file);
        }
        if !walls.is_empty() {
            let file = self.frame_file("walls");
            write_walls(&file, walls, self.wall_segments)?;
            self.pvd.push(time, "", 2, &file)?;
            written.push(file);
        }
        self.pvd.write()?;
        self.frames += 1;
        Ok(written)
    }

    fn frame_file(&self, kind: &str) -> PathBuf {
        self.folder
            .join(format!("{}_{kind}_{:06}.vtu", self.stem, self.frames))
    }
}

/// Cell topology in the layout VTK expects: all point indices in a row, and
/// for each cell the index one past its last entry.
#[derive(Debug, Default)]
struct Cells {
    connectivity: Vec<u64>,
    offsets: Vec<u64>,
    types: Vec<u8>,
}

impl Cells {
    fn push(&mut self, kind: u8, points: impl IntoIterator<Item = u64>) {
        self.connectivity.extend(points);
        self.offsets.push(self.connectivity.len() as u64);
        self.types.push(kind);
    }
}

#[derive(Debug)]
enum Values<'a> {
    F64(&'a [f64]),
    Vec3(&'a [DVec3]),
    I32(Vec<i32>),
}

/// A named data array as it will appear in the file.
#[derive(Debug)]
struct Array<'a> {
    name: &'a str,
    values: Values<'a>,
}

impl<'a> Array<'a> {
    fn i32(name: &'a str, values: Vec<i32>) -> Self {
        Array {
            name,
            values: Values::I32(values),
        }
    }

    fn optional_f64(name: &'a str, values: &'a [f64], n: usize) -> Result<Option<Self>> {
        present(name, values.len(), n).map(|p| {
            p.then_some(Array {
                name,
                values: Values::F64(values),
            })
        })
    }

    fn optional_vec3(name: &'a str, values: &'a [DVec3], n: usize) -> Result<Option<Self>> {
        present(name, values.len(), n).map(|p| {
            p.then_some(Array {
                name,
                values: Values::Vec3(values),
            })
        })
    }

    fn optional_i32(name: &'a str, values: &[u32], n: usize) -> Result<Option<Self>> {
        let converted = values.iter().map(|&v| to_i32(name, v)).collect::<Result<_>>()?;
        Self::optional_i32_owned(name, converted, n)
    }

    fn optional_i32_owned(name: &'a str, values: Vec<i32>, n: usize) -> Result<Option<Self>> {
        present(name, values.len(), n).map(|p| p.then_some(Array::i32(name, values)))
    }

    fn components(&self) -> usize {
        match self.values {
            Values::Vec3(_) => 3,
            _ => 1,
        }
    }

    fn type_name(&self) -> &'static str {
        match self.values {
            Values::I32(_) => "Int32",
            _ => "Float64",
        }
    }
}

/// Checks the empty-or-complete rule for an optional array.
fn present(name: &str, len: usize, n: usize) -> Result<bool> {
    match len {
        0 => Ok(false),
        l if l == n => Ok(true),
        l => Err(OutputError::Invalid(format!(
            "array {name:?} has {l} entries, expected {n} or none"
        ))),
    }
}

fn flatten(arrays: Vec<Option<Array>>) -> Vec<Array> {
    arrays.into_iter().flatten().collect()
}

/// VTK readers take these as signed 32-bit integers.
fn to_i32(name: &str, value: u32) -> Result<i32> {
    i32::try_from(value)
        .map_err(|_| OutputError::Invalid(format!("{name} value {value} does not fit in Int32")))
}

fn index_ids(n: usize) -> Result<Vec<i32>> {
    i32::try_from(n)
        .map(|n| (0..n).collect())
        .map_err(|_| OutputError::Invalid(format!("{n} particles are too many for Int32 ids")))
}

/// Triangulation-free wall geometry: one polygon or quad per face.
#[derive(Debug, Default)]
struct WallMesh {
    points: Vec<DVec3>,
    cells: Cells,
    wall_ids: Vec<u32>,
}

impl WallMesh {
    fn add(&mut self, wall: &Wall, segments: usize) -> Result<()> {
        match wall.shape {
            WallShape::Disk {
                center,
                normal,
                radius,
            } => {
                let (u, v) = plane_basis(unit(normal, wall.id)?);
                positive(radius, "radius", wall.id)?;
                let ring = circle(center, u, v, radius, segments);
                self.add_polygon(wall.id, ring);
            }
            WallShape::Square {
                center,
                normal,
                half_size,
            } => {
                let (u, v) = plane_basis(unit(normal, wall.id)?);
                positive(half_size, "half size", wall.id)?;
                let (u, v) = (u * half_size, v * half_size);
                let corners = vec![center - u - v, center + u - v, center + u + v, center - u + v];
                self.add_polygon(wall.id, corners);
            }
            WallShape::Cylinder {
                base,
                axis,
                radius,
                height,
            } => {
                let axis = unit(axis, wall.id)?;
                positive(radius, "radius", wall.id)?;
                positive(height.abs(), "height", wall.id)?;
                self.add_cylinder(wall.id, base, axis, radius, height, segments);
            }
        }
        Ok(())
    }

    fn add_polygon(&mut self, id: u32, corners: Vec<DVec3>) {
        let first = self.points.len() as u64;
        let count = corners.len() as u64;
        self.points.extend(corners);
        self.cells.push(VTK_POLYGON, first..first + count);
        self.wall_ids.push(id);
    }

    /// Bottom ring then top ring; each quad runs counter-clockwise seen from
    /// outside, so its normal points away from the axis.
    fn add_cylinder(&mut self, id: u32, base: DVec3, axis: DVec3, radius: f64, height: f64, segments: usize) {
        let (u, v) = plane_basis(axis);
        let bottom = self.points.len() as u64;
        let ring = circle(base, u, v, radius, segments);
        let lift = axis * height;
        self.points.extend(ring.iter().copied());
        self.points.extend(ring.iter().map(|&p| p + lift));
        let top = bottom + segments as u64;
        let n = segments as u64;
        for i in 0..n {
            let j = (i + 1) % n;
            self.cells
                .push(VTK_QUAD, [bottom + i, bottom + j, top + j, top + i]);
            self.wall_ids.push(id);
        }
    }
}

fn unit(direction: DVec3, id: u32) -> Result<DVec3> {
    direction
        .try_normalize()
        .ok_or_else(|| OutputError::Invalid(format!("wall {id} has a zero or invalid direction")))
}

fn positive(value: f64, what: &str, id: u32) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(OutputError::Invalid(format!("wall {id} has {what} {value}")))
    }
}

/// Two unit vectors spanning the plane normal to `n` with `u × v = n`.
///
/// `u` is built from the coordinate axis least aligned with `n`, so a wall
/// facing along a coordinate axis gets edges along the other two axes
/// instead of an arbitrary twist.
fn plane_basis(n: DVec3) -> (DVec3, DVec3) {
    let a = n.abs();
    let seed = if a.x <= a.y && a.x <= a.z {
        DVec3::X
    } else if a.y <= a.z {
        DVec3::Y
    } else {
        DVec3::Z
    };
    let u = (seed - n * seed.dot(n)).normalize();
    (u, n.cross(u))
}

fn circle(center: DVec3, u: DVec3, v: DVec3, radius: f64, segments: usize) -> Vec<DVec3> {
    (0..segments)
        .map(|i| {
            let angle = std::f64::consts::TAU * i as f64 / segments as f64;
            center + radius * (angle.cos() * u + angle.sin() * v)
        })
        .collect()
}

/// Everything one `.vtu` file holds.
struct Grid<'a> {
    points: &'a [DVec3],
    cells: &'a Cells,
    point_data: &'a [Array<'a>],
    cell_data: &'a [Array<'a>],
}

fn write_grid(path: &Path, grid: &Grid) -> Result<()> {
    let file = File::create(path).map_err(io_error(path))?;
    let mut out = BufWriter::new(file);
    write_grid_to(&mut out, grid)
        .and_then(|_| out.flush())
        .map_err(io_error(path))
}

fn write_grid_to(out: &mut impl Write, grid: &Grid) -> std::io::Result<()> {
    writeln!(out, "<?xml version=\"1.0\"?>")?;
    writeln!(
        out,
        "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">"
    )?;
    writeln!(out, "  <UnstructuredGrid>")?;
    writeln!(
        out,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        grid.points.len(),
        grid.cells.types.len()
    )?;
    write_attribute_block(out, "PointData", grid.point_data)?;
    write_attribute_block(out, "CellData", grid.cell_data)?;
    writeln!(out, "      <Points>")?;
    open_array(out, "Float64", None, 3)?;
    for p in grid.points {
        writeln!(out, "{} {} {}", Exact(p.x), Exact(p.y), Exact(p.z))?;
    }
    close_array(out)?;
    writeln!(out, "      </Points>")?;
    writeln!(out, "      <Cells>")?;
    write_integers(out, "Int64", "connectivity", &grid.cells.connectivity)?;
    write_integers(out, "Int64", "offsets", &grid.cells.offsets)?;
    write_integers(out, "UInt8", "types", &grid.cells.types)?;
    writeln!(out, "      </Cells>")?;
    writeln!(out, "    </Piece>")?;
    writeln!(out, "  </UnstructuredGrid>")?;
    writeln!(out, "</VTKFile>")
}

/// Writes `<PointData>` or `<CellData>`, marking the first scalar and first
/// vector array as active so ParaView colours and glyphs something useful
/// without extra clicks.
fn write_attribute_block(out: &mut impl Write, tag: &str, arrays: &[Array]) -> std::io::Result<()> {
    let scalars = arrays.iter().find(|a| a.components() == 1);
    let vectors = arrays.iter().find(|a| a.components() == 3);
    write!(out, "      <{tag}")?;
    if let Some(a) = scalars {
        write!(out, " Scalars=\"{}\"", escape(a.name))?;
    }
    if let Some(a) = vectors {
        write!(out, " Vectors=\"{}\"", escape(a.name))?;
    }
    writeln!(out, ">")?;
    for array in arrays {
        open_array(out, array.type_name(), Some(array.name), array.components())?;
        match &array.values {
            Values::F64(values) => {
                for &v in *values {
                    writeln!(out, "{}", Exact(v))?;
                }
            }
            Values::Vec3(values) => {
                for v in *values {
                    writeln!(out, "{} {} {}", Exact(v.x), Exact(v.y), Exact(v.z))?;
                }
            }
            Values::I32(values) => {
                for v in values {
                    writeln!(out, "{v}")?;
                }
            }
        }
        close_array(out)?;
    }
    writeln!(out, "      </{tag}>")
}

fn open_array(
    out: &mut impl Write,
    kind: &str,
    name: Option<&str>,
    components: usize,
) -> std::io::Result<()> {
    write!(out, "        <DataArray type=\"{kind}\"")?;
    if let Some(name) = name {
        write!(out, " Name=\"{}\"", escape(name))?;
    }
    if components != 1 {
        write!(out, " NumberOfComponents=\"{components}\"")?;
    }
    writeln!(out, " format=\"ascii\">")
}

fn close_array(out: &mut impl Write) -> std::io::Result<()> {
    writeln!(out, "        </DataArray>")
}

fn write_integers<T: std::fmt::Display>(
    out: &mut impl Write,
    kind: &str,
    name: &str,
    values: &[T],
) -> std::io::Result<()> {
    open_array(out, kind, Some(name), 1)?;
    for v in values {
        writeln!(out, "{v}")?;
    }
    close_array(out)
}

/// The number of a frame file `<stem>_<kind>_NNNNNN.vtu`.
fn frame_number(file: &str) -> Option<usize> {
    file.strip_suffix(".vtu")?.rsplit('_').next()?.parse().ok()
}

/// The inverse of `escape`.
fn unescape(text: &str) -> String {
    text.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// Escapes text for use inside a double-quoted XML attribute.
fn escape(text: &str) -> String {
    let mut escaped = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => escaped.push_str("&amp;"),
            '<' => escaped.push_str("&lt;"),
            '>' => escaped.push_str("&gt;"),
            '"' => escaped.push_str("&quot;"),
            '\'' => escaped.push_str("&apos;"),
            c => escaped.push(c),
        }
    }
    escaped
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Just enough XML to check what the writers produce: elements,
    /// attributes, text, and properly nested closing tags.
    #[derive(Debug)]
    struct Element {
        name: String,
        attributes: Vec<(String, String)>,
        children: Vec<Element>,
        text: String,
    }

    impl Element {
        fn attr(&self, key: &str) -> Option<&str> {
            self.attributes
                .iter()
                .find(|(k, _)| k == key)
                .map(|(_, v)| v.as_str())
        }

        fn find(&self, name: &str) -> Option<&Element> {
            if self.name == name {
                return Some(self);
            }
            self.children.iter().find_map(|c| c.find(name))
        }

        fn array(&self, block: &str, name: &str) -> Option<&Element> {
            self.find(block)?
                .children
                .iter()
                .find(|c| c.attr("Name") == Some(name))
        }

        fn numbers(&self) -> Vec<f64> {
            self.text.split_whitespace().map(|t| t.parse().unwrap()).collect()
        }
    }

    fn parse_attributes(body: &str) -> Vec<(String, String)> {
        let mut attributes = Vec::new();
        let mut rest = body;
        while let Some(eq) = rest.find('=') {
            let key = rest[..eq].trim().to_string();
            let after = &rest[eq + 1..];
            assert!(after.starts_with('"'), "unquoted attribute in {body}");
            let end = after[1..].find('"').expect("unterminated attribute");
            attributes.push((key, unescape(&after[1..1 + end])));
            rest = &after[end + 2..];
        }
        assert!(rest.trim().is_empty(), "stray text {rest:?} in tag");
        attributes
    }

    fn parse_xml(text: &str) -> Element {
        let body = text.strip_prefix("<?xml version=\"1.0\"?>").expect("declaration");
        let mut stack = vec![Element {
            name: String::new(),
            attributes: vec![],
            children: vec![],
            text: String::new(),
        }];
        let mut rest = body;
        while let Some(open) = rest.find('<') {
            stack.last_mut().unwrap().text.push_str(&rest[..open]);
            let close = rest[open..].find('>').expect("unclosed tag") + open;
            let tag = &rest[open + 1..close];
            rest = &rest[close + 1..];
            if let Some(name) = tag.strip_prefix('/') {
                let done = stack.pop().unwrap();
                assert_eq!(done.name, name.trim(), "mismatched closing tag");
                stack.last_mut().unwrap().children.push(done);
                continue;
            }
            let self_closing = tag.ends_with('/');
            let tag = tag.trim_end_matches('/');
            let (name, attrs) = tag.split_once(' ').unwrap_or((tag, ""));
            let element = Element {
                name: name.to_string(),
                attributes: parse_attributes(attrs),
                children: vec![],
                text: String::new(),
            };
            if self_closing {
                stack.last_mut().unwrap().children.push(element);
            } else {
                stack.push(element);
            }
        }
        assert!(rest.trim().is_empty());
        assert_eq!(stack.len(), 1, "unclosed elements");
        let mut root = stack.pop().unwrap();
        assert_eq!(root.children.len(), 1, "one document element");
        root.children.pop().unwrap()
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("dembpm-output-vtk-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn read(path: &Path) -> Element {
        parse_xml(&std::fs::read_to_string(path).unwrap())
    }

    fn piece_counts(doc: &Element) -> (usize, usize) {
        let piece = doc.find("Piece").unwrap();
        (
            piece.attr("NumberOfPoints").unwrap().parse().unwrap(),
            piece.attr("NumberOfCells").unwrap().parse().unwrap(),
        )
    }

    fn flat(vectors: &[DVec3]) -> Vec<f64> {
        vectors.iter().flat_map(|v| v.to_array()).collect()
    }

    #[test]
    fn particles_round_trip() {
        let dir = scratch("particles");
        let positions = [DVec3::new(0.0, 1.0 / 3.0, -2.0), DVec3::new(1e-7, 2.5e20, 0.125)];
        let velocities = [DVec3::X, DVec3::new(0.1, 0.2, 0.3)];
        let radii = [1e-3, 2.5e-3];
        let energy = [0.5, 0.25];
        let frame = ParticleFrame {
            positions: &positions,
            radii: &radii,
            velocities: &velocities,
            materials: &[0, 7],
            ids: &[10, 11],
            scalars: &[("energy_J", &energy)],
            ..Default::default()
        };
        let path = dir.join("p.vtu");
        write_particles(&path, &frame).unwrap();
        let doc = read(&path);
        assert_eq!(doc.name, "VTKFile");
        assert_eq!(doc.attr("type"), Some("UnstructuredGrid"));
        assert_eq!(piece_counts(&doc), (2, 2));
        let points = &doc.find("Points").unwrap().children[0];
        assert_eq!(points.numbers(), flat(&positions));
        assert_eq!(doc.array("PointData", "radius").unwrap().numbers(), radii);
        assert_eq!(
            doc.array("PointData", "velocity").unwrap().numbers(),
            flat(&velocities)
        );
        assert_eq!(
            doc.array("PointData", "velocity")
                .unwrap()
                .attr("NumberOfComponents"),
            Some("3")
        );
        assert!(doc.array("PointData", "angular_velocity").is_none());
        let material = doc.array("PointData", "material").unwrap();
        assert_eq!(material.attr("type"), Some("Int32"));
        assert_eq!(material.numbers(), vec![0.0, 7.0]);
        assert_eq!(doc.array("PointData", "id").unwrap().numbers(), vec![10.0, 11.0]);
        assert_eq!(doc.array("PointData", "energy_J").unwrap().numbers(), energy);
        assert_eq!(doc.array("Cells", "types").unwrap().numbers(), vec![1.0, 1.0]);
        assert_eq!(doc.array("Cells", "offsets").unwrap().numbers(), vec![1.0, 2.0]);
        assert_eq!(doc.find("PointData").unwrap().attr("Scalars"), Some("radius"));
    }

    #[test]
    fn particle_ids_default_to_indices_and_lengths_are_checked() {
        let dir = scratch("ids");
        let positions = [DVec3::ZERO; 3];
        let path = dir.join("p.vtu");
        write_particles(
            &path,
            &ParticleFrame {
                positions: &positions,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(
            read(&path).array("PointData", "id").unwrap().numbers(),
            vec![0.0, 1.0, 2.0]
        );

        let bad = ParticleFrame {
            positions: &positions,
            radii: &[1.0],
            ..Default::default()
        };
        assert!(matches!(
            write_particles(&path, &bad),
            Err(OutputError::Invalid(_))
        ));
        let huge = ParticleFrame {
            positions: &positions,
            materials: &[0, 1, u32::MAX],
            ..Default::default()
        };
        assert!(write_particles(&path, &huge).is_err());
    }

    #[test]
    fn empty_frame_is_valid() {
        let dir = scratch("empty");
        let path = dir.join("p.vtu");
        write_particles(&path, &ParticleFrame::default()).unwrap();
        assert_eq!(piece_counts(&read(&path)), (0, 0));
    }

    #[test]
    fn bonds_round_trip() {
        let dir = scratch("bonds");
        let positions = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let frame = BondFrame {
            positions: &positions,
            pairs: &[(0, 1), (1, 2)],
            intact: &[true, false],
            class: &[3, 4],
            force: &[12.5, 0.0],
            ..Default::default()
        };
        let path = dir.join("b.vtu");
        write_bonds(&path, &frame).unwrap();
        let doc = read(&path);
        assert_eq!(piece_counts(&doc), (3, 2));
        assert_eq!(
            doc.array("Cells", "connectivity").unwrap().numbers(),
            vec![0.0, 1.0, 1.0, 2.0]
        );
        assert_eq!(doc.array("Cells", "offsets").unwrap().numbers(), vec![2.0, 4.0]);
        assert_eq!(doc.array("Cells", "types").unwrap().numbers(), vec![3.0, 3.0]);
        assert_eq!(doc.array("CellData", "intact").unwrap().numbers(), vec![1.0, 0.0]);
        assert_eq!(doc.array("CellData", "class").unwrap().numbers(), vec![3.0, 4.0]);
        assert!(doc.array("CellData", "model").is_none());
        assert_eq!(doc.array("CellData", "force").unwrap().numbers(), vec![12.5, 0.0]);

        let dangling = BondFrame {
            positions: &positions,
            pairs: &[(0, 3)],
            ..Default::default()
        };
        assert!(write_bonds(&path, &dangling).is_err());
    }

    #[test]
    fn walls_have_expected_geometry() {
        let dir = scratch("walls");
        let walls = [
            Wall {
                id: 0,
                shape: WallShape::Square {
                    center: DVec3::ZERO,
                    normal: DVec3::Z * 2.0,
                    half_size: 0.5,
                },
            },
            Wall {
                id: 1,
                shape: WallShape::Disk {
                    center: DVec3::Z,
                    normal: -DVec3::Z,
                    radius: 2.0,
                },
            },
            Wall {
                id: 5,
                shape: WallShape::Cylinder {
                    base: DVec3::ZERO,
                    axis: DVec3::Z,
                    radius: 1.0,
                    height: 3.0,
                },
            },
        ];
        let path = dir.join("w.vtu");
        write_walls(&path, &walls, 8).unwrap();
        let doc = read(&path);
        assert_eq!(piece_counts(&doc), (4 + 8 + 16, 1 + 1 + 8));
        let types = doc.array("Cells", "types").unwrap().numbers();
        assert_eq!(&types[..2], &[7.0, 7.0]);
        assert!(types[2..].iter().all(|&t| t == 9.0));
        let ids = doc.array("CellData", "wall_id").unwrap().numbers();
        assert_eq!(&ids[..3], &[0.0, 1.0, 5.0]);

        let coords = doc.find("Points").unwrap().children[0].numbers();
        let points: Vec<DVec3> = coords.chunks(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect();
        // Square facing +z is axis aligned.
        assert_eq!(points[0], DVec3::new(-0.5, -0.5, 0.0));
        assert_eq!(points[2], DVec3::new(0.5, 0.5, 0.0));
        // Disk points lie on the circle in the plane z = 1.
        for p in &points[4..12] {
            assert!((p.z - 1.0).abs() < 1e-15 && ((p.x * p.x + p.y * p.y).sqrt() - 2.0).abs() < 1e-12);
        }
        // Cylinder quads face outward.
        let conn = doc.array("Cells", "connectivity").unwrap().numbers();
        let quad: Vec<DVec3> = conn[12..16].iter().map(|&i| points[i as usize]).collect();
        let normal = (quad[1] - quad[0]).cross(quad[2] - quad[1]);
        let centre = (quad[0] + quad[1] + quad[2] + quad[3]) / 4.0;
        assert!(normal.dot(DVec3::new(centre.x, centre.y, 0.0)) > 0.0);

        let flat = [Wall {
            id: 0,
            shape: WallShape::Disk {
                center: DVec3::ZERO,
                normal: DVec3::ZERO,
                radius: 1.0,
            },
        }];
        assert!(write_walls(&path, &flat, 8).is_err());
        assert!(write_walls(&path, &walls, 2).is_err());
    }

    #[test]
    fn plane_basis_is_right_handed_and_orthonormal() {
        for n in [
            DVec3::X,
            DVec3::Y,
            -DVec3::Z,
            DVec3::new(1.0, 2.0, -3.0).normalize(),
        ] {
            let (u, v) = plane_basis(n);
            assert!(u.dot(n).abs() < 1e-15 && v.dot(n).abs() < 1e-15 && u.dot(v).abs() < 1e-15);
            assert!((u.length() - 1.0).abs() < 1e-15 && (v.length() - 1.0).abs() < 1e-15);
            assert!((u.cross(v) - n).length() < 1e-15);
        }
    }

    #[test]
    fn series_groups_parts_per_frame_and_rewrites_the_index() {
        let dir = scratch("series");
        let mut series = VtkSeries::new(dir.join("frames"), "run").unwrap();
        let positions = [DVec3::ZERO, DVec3::X];
        let particles = ParticleFrame {
            positions: &positions,
            ..Default::default()
        };
        let bonds = BondFrame {
            positions: &positions,
            pairs: &[(0, 1)],
            ..Default::default()
        };
        let walls = [Wall {
            id: 0,
            shape: WallShape::Square {
                center: DVec3::ZERO,
                normal: DVec3::Y,
                half_size: 1.0,
            },
        }];
        let first = series.write_frame(0.0, &particles, Some(&bonds), &walls).unwrap();
        assert_eq!(first.len(), 3);
        assert!(first.iter().all(|f| f.exists()));
        series.write_frame(2.5e-4, &particles, None, &[]).unwrap();

        let doc = read(series.pvd().path());
        assert_eq!(doc.attr("type"), Some("Collection"));
        let sets = &doc.find("Collection").unwrap().children;
        assert_eq!(sets.len(), 4);
        let summary: Vec<(f64, &str, &str)> = sets
            .iter()
            .map(|s| {
                (
                    s.attr("timestep").unwrap().parse().unwrap(),
                    s.attr("part").unwrap(),
                    s.attr("file").unwrap(),
                )
            })
            .collect();
        assert_eq!(summary[0], (0.0, "0", "run_particles_000000.vtu"));
        assert_eq!(summary[1], (0.0, "1", "run_bonds_000000.vtu"));
        assert_eq!(summary[2], (0.0, "2", "run_walls_000000.vtu"));
        assert_eq!(summary[3], (2.5e-4, "0", "run_particles_000001.vtu"));
        assert!(sets.iter().all(|s| s.attr("group") == Some("")));
        assert!(!dir.join("frames/run.pvd.partial").exists());
    }

    /// A series resumed at the time of its second frame keeps the index entries of the first two
    /// (the third was written after that checkpoint) and numbers its next frame 2; the index reads
    /// back exactly as written, escaped names and times included.
    #[test]
    fn a_resumed_series_keeps_the_frames_up_to_its_checkpoint_and_numbers_on() {
        let dir = scratch("resume");
        let positions = [DVec3::ZERO, DVec3::X];
        let particles = ParticleFrame {
            positions: &positions,
            ..Default::default()
        };
        let times = [0.0, 1.0e-5 / 3.0, 2.0e-5];
        let mut series = VtkSeries::new(dir.join("f"), "a&b").unwrap();
        for t in times {
            series.write_frame(t, &particles, None, &[]).unwrap();
        }
        let written = series.pvd().entries().to_vec();
        assert_eq!(
            PvdSeries::read(series.pvd().path()).unwrap().entries(),
            &written[..]
        );

        let mut resumed = VtkSeries::resume(dir.join("f"), "a&b", times[1]).unwrap();
        assert_eq!(resumed.pvd().entries(), &written[..2]);
        let next = resumed.write_frame(3.0e-5, &particles, None, &[]).unwrap();
        assert_eq!(next, vec![dir.join("f/a&b_particles_000002.vtu")]);
        let index = PvdSeries::read(resumed.pvd().path()).unwrap();
        let files: Vec<&str> = index.entries().iter().map(|e| e.file.as_str()).collect();
        assert_eq!(
            files,
            [
                "a&b_particles_000000.vtu",
                "a&b_particles_000001.vtu",
                "a&b_particles_000002.vtu"
            ]
        );

        let fresh = VtkSeries::resume(dir.join("none"), "x", 1.0).unwrap();
        assert!(fresh.pvd().entries().is_empty());
        std::fs::write(
            dir.join("f/bad.pvd"),
            "<DataSet timestep=\"x\" group=\"\" part=\"0\" file=\"a\"/>\n",
        )
        .unwrap();
        let e = PvdSeries::read(dir.join("f/bad.pvd")).unwrap_err().to_string();
        assert!(e.contains("bad.pvd:1") && e.contains("timestep"), "{e}");
    }

    #[test]
    fn pvd_escapes_names_and_keeps_outside_paths() {
        let dir = scratch("pvd");
        let mut pvd = PvdSeries::new(dir.join("a.pvd"));
        pvd.add_frame(1.0, &[dir.join("x&y.vtu"), PathBuf::from("/elsewhere/z.vtu")])
            .unwrap();
        let doc = read(pvd.path());
        let sets = &doc.find("Collection").unwrap().children;
        assert_eq!(sets[0].attr("file"), Some("x&y.vtu"));
        assert_eq!(sets[1].attr("file"), Some("/elsewhere/z.vtu"));
        assert_eq!(sets[1].attr("part"), Some("1"));
        assert!(pvd.push(f64::NAN, "", 0, "n.vtu").is_err());
    }
}
