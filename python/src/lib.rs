//! `cdpr_boundary._native`: the Python binding of the cdpr-boundary library (PyO3, abi3).
//!
//! The Python package `cdpr_boundary` (python/cdpr_boundary/) wraps this module: it converts
//! arrays (any dtype, layout or alignment) to aligned float64 before they reach here, turns JSON
//! documents into dicts, and adds the Dask sweep. Every computation here releases the GIL.

use cdpr_boundary as cb;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;

create_exception!(
    _native,
    BadInputError,
    PyValueError,
    "The input cannot be used as given (a robot file, a request, a value): exit class 2."
);
create_exception!(
    _native,
    InternalError,
    PyRuntimeError,
    "The tool caught itself wrong or a solver failed (a bug, please report it): exit class 3."
);

/// The library's error as the Python exception of its class.
fn py_err(e: &(dyn std::error::Error + 'static)) -> PyErr {
    match cb::error_class(e) {
        Some(cb::ErrorClass::BadInput | cb::ErrorClass::Io) => {
            BadInputError::new_err(e.to_string())
        }
        _ => InternalError::new_err(e.to_string()),
    }
}

fn bad(message: String) -> PyErr {
    BadInputError::new_err(message)
}

/// Degrees `[a, b, g]` from what a caller gave: three angles (spatial), one (planar), none
/// (point masses, or zero rotation).
fn orientation(robot: &cb::Robot, given: Option<Vec<f64>>) -> PyResult<[f64; 3]> {
    let Some(v) = given else { return Ok([0.0; 3]) };
    let kind = robot.kind;
    match (kind.orientation_angles(), kind.orientation_from_angles(&v)) {
        (0, _) => Err(bad(format!(
            "orientation: robot `{}` is a point mass ({}) and has no orientation",
            robot.name, robot.kind
        ))),
        (_, Some(o)) => Ok(o),
        (3, None) => Err(bad(format!(
            "orientation: a spatial robot takes 3 angles (degrees), got {}",
            v.len()
        ))),
        (_, None) => Err(bad(format!(
            "orientation: a planar robot takes 1 angle (phi, degrees), got {}",
            v.len()
        ))),
    }
}

fn slice_spec(
    robot: &cb::Robot,
    axis: Option<(cb::Axis, f64)>,
    orientation_deg: Option<Vec<f64>>,
    bounds: Option<Vec<f64>>,
    tolerance: Option<f64>,
) -> PyResult<cb::SliceSpec> {
    let mut spec = match axis {
        Some((a, v)) => cb::SliceSpec::at(a, v),
        None => cb::SliceSpec::planar(),
    };
    spec = spec.orientation(orientation(robot, orientation_deg)?);
    if let Some(b) = bounds {
        let [x0, x1, y0, y1] = b[..] else {
            return Err(bad(format!(
                "bounds: expected 4 numbers (min0, max0, min1, max1), got {}",
                b.len()
            )));
        };
        spec = spec.bounds([x0, x1, y0, y1]);
    }
    if let Some(t) = tolerance {
        spec = spec.tolerance(t);
    }
    Ok(spec)
}

/// `spec` with the faces the figure needs ([`PySlice::svg`]): the command line draws a count map
/// past [`cb::MAX_LEGEND_SUB_ROBOTS`] sub-robots. The faces change the figure, not the slice,
/// so areas alone never ask for them.
fn with_figure_faces(robot: &cb::Robot, mut spec: cb::SliceSpec) -> PyResult<cb::SliceSpec> {
    let sub_robots = cb::MinorSet::new(robot.cable_count(), robot.dof())
        .map_err(|e| py_err(&e))?
        .sub_robots
        .len();
    spec.faces = cb::needs_faces(sub_robots, cb::SvgOptions::default());
    Ok(spec)
}

fn one_axis(x: Option<f64>, y: Option<f64>, z: Option<f64>) -> PyResult<Option<(cb::Axis, f64)>> {
    match (x, y, z) {
        (None, None, None) => Ok(None),
        (Some(v), None, None) => Ok(Some((cb::Axis::X, v))),
        (None, Some(v), None) => Ok(Some((cb::Axis::Y, v))),
        (None, None, Some(v)) => Ok(Some((cb::Axis::Z, v))),
        _ => Err(bad("give at most one of x, y and z".into())),
    }
}

fn mesh_spec(
    robot: &cb::Robot,
    orientation_deg: Option<Vec<f64>>,
    bounds: Option<Vec<f64>>,
    tolerance: Option<f64>,
) -> PyResult<cb::MeshSpec> {
    let bounds = match bounds {
        None => None,
        Some(b) => match b[..] {
            [x0, x1, y0, y1, z0, z1] => Some([x0, x1, y0, y1, z0, z1]),
            _ => {
                return Err(bad(format!(
                    "bounds: expected 6 numbers (x0, x1, y0, y1, z0, z1), got {}",
                    b.len()
                )))
            }
        },
    };
    Ok(cb::MeshSpec {
        orientation_deg: orientation(robot, orientation_deg)?,
        bounds,
        tolerance,
    })
}

fn text_of(write: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>) -> PyResult<String> {
    let mut buf = Vec::new();
    write(&mut buf).map_err(|e| InternalError::new_err(e.to_string()))?;
    String::from_utf8(buf).map_err(|e| InternalError::new_err(e.to_string()))
}

/// A cable robot (see the package's `Robot`).
#[pyclass(name = "Robot", module = "cdpr_boundary._native", frozen)]
struct PyRobot {
    inner: cb::Robot,
}

#[pymethods]
impl PyRobot {
    /// A built-in robot by name.
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<PyRobot> {
        match cb::builtin(name) {
            Some(inner) => Ok(PyRobot { inner }),
            None => Err(bad(format!(
                "no built-in robot `{name}`; the built-in robots are {}",
                cb::BUILTIN_NAMES.join(", ")
            ))),
        }
    }

    /// A robot file (TOML, JSON, or a CASPR model's NAME_cables.xml).
    #[staticmethod]
    #[pyo3(signature = (path, bodies=None, cable_set=None))]
    fn load(path: &str, bodies: Option<PathBuf>, cable_set: Option<String>) -> PyResult<PyRobot> {
        let opts = cb::LoadOptions { bodies, cable_set };
        cb::Robot::load_with(path, &opts)
            .map(|inner| PyRobot { inner })
            .map_err(|e| py_err(&e))
    }

    /// A robot from the JSON of a robot file.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<PyRobot> {
        cb::Robot::from_json_str(text, "robot")
            .map(|inner| PyRobot { inner })
            .map_err(|e| py_err(&e))
    }

    /// The robot as the JSON of a robot file.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner.to_file())
            .map_err(|e| InternalError::new_err(e.to_string()))
    }

    /// The robot as this project's TOML.
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind.as_str()
    }

    #[getter]
    fn cable_count(&self) -> usize {
        self.inner.cable_count()
    }

    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    #[getter]
    fn fingerprint(&self) -> String {
        self.inner.fingerprint()
    }

    /// One pose, as the JSON of `cdpr-boundary pose --json`.
    #[pyo3(signature = (position, orientation=None, wrench=None))]
    fn pose_json(
        &self,
        py: Python<'_>,
        position: Vec<f64>,
        orientation: Option<Vec<f64>>,
        wrench: Option<Vec<f64>>,
    ) -> PyResult<String> {
        let pose = pose_of(&self.inner, &position, orientation)?;
        let robot = &self.inner;
        let rep = py
            .detach(|| cb::analyze_pose(robot, &pose, wrench.as_deref()))
            .map_err(|e| py_err(&e))?;
        text_of(|w| cb::write_pose_json(&rep, Some(robot), w, false))
    }

    /// An exact slice.
    #[pyo3(signature = (*, x=None, y=None, z=None, orientation=None, bounds=None, tolerance=None))]
    #[allow(clippy::too_many_arguments)]
    fn slice(
        &self,
        py: Python<'_>,
        x: Option<f64>,
        y: Option<f64>,
        z: Option<f64>,
        orientation: Option<Vec<f64>>,
        bounds: Option<Vec<f64>>,
        tolerance: Option<f64>,
    ) -> PyResult<PySlice> {
        let spec = with_figure_faces(
            &self.inner,
            slice_spec(
                &self.inner,
                one_axis(x, y, z)?,
                orientation,
                bounds,
                tolerance,
            )?,
        )?;
        let robot = &self.inner;
        let r = py
            .detach(|| cb::compute_slice(robot, &spec))
            .map_err(|e| py_err(&e))?;
        Ok(PySlice {
            r,
            robot: robot.clone(),
        })
    }

    /// A slice of the wrench-feasible workspace; `feasible` is the request as JSON (the fields
    /// of the library's `FeasibleSpec`: force_min, force_max, wrenches, wrench_box, payload, com,
    /// resolution).
    #[pyo3(signature = (feasible, *, x=None, y=None, z=None, orientation=None, bounds=None, tolerance=None))]
    #[allow(clippy::too_many_arguments)]
    fn feasible_slice(
        &self,
        py: Python<'_>,
        feasible: &str,
        x: Option<f64>,
        y: Option<f64>,
        z: Option<f64>,
        orientation: Option<Vec<f64>>,
        bounds: Option<Vec<f64>>,
        tolerance: Option<f64>,
    ) -> PyResult<PyFeasibleSlice> {
        let request: cb::FeasibleSpec =
            serde_json::from_str(feasible).map_err(|e| bad(format!("feasible: {e}")))?;
        let spec = slice_spec(
            &self.inner,
            one_axis(x, y, z)?,
            orientation,
            bounds,
            tolerance,
        )?
        .feasible(request);
        let robot = &self.inner;
        // The controllable slice beside it, as the command line draws and records it.
        let (s, controllable) = py.detach(|| {
            let s = cb::compute_feasible_slice(robot, &spec);
            let c = cb::compute_slice(robot, &spec).ok().map(|c| c.workspace);
            (s, c)
        });
        Ok(PyFeasibleSlice {
            s: s.map_err(|e| py_err(&e))?,
            controllable,
            robot: robot.clone(),
        })
    }

    /// One pose's capacity margin, as the JSON of `cdpr-boundary pose --feasible --json`
    /// (without the robot and pose fields); `feasible` as for `feasible_slice`.
    #[pyo3(signature = (position, feasible, orientation=None))]
    fn feasible_pose_json(
        &self,
        py: Python<'_>,
        position: Vec<f64>,
        feasible: &str,
        orientation: Option<Vec<f64>>,
    ) -> PyResult<String> {
        let request: cb::FeasibleSpec =
            serde_json::from_str(feasible).map_err(|e| bad(format!("feasible: {e}")))?;
        let pose = pose_of(&self.inner, &position, orientation)?;
        let robot = &self.inner;
        let rep = py
            .detach(|| cb::analyze_feasible_pose(robot, &pose, &request))
            .map_err(|e| py_err(&e))?;
        serde_json::to_string(&rep).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// The 3-D workspace as a closed mesh.
    #[pyo3(signature = (*, orientation=None, bounds=None, tolerance=None))]
    fn mesh(
        &self,
        py: Python<'_>,
        orientation: Option<Vec<f64>>,
        bounds: Option<Vec<f64>>,
        tolerance: Option<f64>,
    ) -> PyResult<PyMesh> {
        let spec = mesh_spec(&self.inner, orientation, bounds, tolerance)?;
        let robot = &self.inner;
        let m = py
            .detach(|| cb::compute_mesh(robot, &spec))
            .map_err(|e| py_err(&e))?;
        Ok(PyMesh {
            m,
            robot: robot.clone(),
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot({:?}, {}, {} cables)",
            self.inner.name,
            self.inner.kind,
            self.inner.cable_count()
        )
    }
}

/// A polyline of arcs as one k×2 array (each arc's first point is the last one's end).
fn loop_points(arcs: &[cb::Arc]) -> Array2<f64> {
    let mut flat = Vec::new();
    for (i, a) in arcs.iter().enumerate() {
        let skip = usize::from(i > 0 && !a.points.is_empty());
        for p in &a.points[skip..] {
            flat.extend_from_slice(p);
        }
    }
    let n = flat.len() / 2;
    Array2::from_shape_vec((n, 2), flat).unwrap_or_else(|_| Array2::zeros((0, 2)))
}

/// The pose at `position` (the robot's dimension of coordinates) and `orientation`.
fn pose_of(
    robot: &cb::Robot,
    position: &[f64],
    orientation: Option<Vec<f64>>,
) -> PyResult<cb::Pose> {
    let dim = robot.kind.dim();
    if position.len() != dim {
        return Err(bad(format!(
            "position: a {} robot takes {dim} coordinates, got {}",
            robot.kind,
            position.len()
        )));
    }
    let mut p = [0.0; 3];
    p[..dim].copy_from_slice(position);
    Ok(cb::Pose {
        position: p,
        orientation_deg: self::orientation(robot, orientation)?,
    })
}

/// Regions as (outer k×2 array, [hole arrays]) pairs.
#[allow(clippy::type_complexity)]
fn region_arrays<'py>(
    py: Python<'py>,
    w: &cb::Regions,
) -> Vec<(Bound<'py, PyArray2<f64>>, Vec<Bound<'py, PyArray2<f64>>>)> {
    w.regions
        .iter()
        .map(|g| {
            (
                loop_points(&g.outer).into_pyarray(py),
                g.holes
                    .iter()
                    .map(|h| loop_points(h).into_pyarray(py))
                    .collect(),
            )
        })
        .collect()
}

/// An exact slice (see the package's `Slice`).
#[pyclass(name = "Slice", module = "cdpr_boundary._native", frozen)]
struct PySlice {
    r: cb::SliceResult,
    robot: cb::Robot,
}

#[pymethods]
impl PySlice {
    /// The workspace's area in the slice, square metres.
    #[getter]
    fn area(&self) -> f64 {
        self.r.workspace.area
    }

    /// The workspace's regions: (outer boundary k×2, [hole boundaries]), counter-clockwise
    /// outer loops and clockwise holes, metres in the slice's two free axes.
    #[getter]
    #[allow(clippy::type_complexity)]
    fn regions<'py>(
        &self,
        py: Python<'py>,
    ) -> Vec<(Bound<'py, PyArray2<f64>>, Vec<Bound<'py, PyArray2<f64>>>)> {
        region_arrays(py, &self.r.workspace)
    }

    /// The names of the slice's two free axes.
    #[getter]
    fn axes(&self) -> (&'static str, &'static str) {
        (self.r.axes[0].name(), self.r.axes[1].name())
    }

    /// The box in the two free axes, `((min0, max0), (min1, max1))`.
    #[getter]
    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let b = self.r.bounds;
        ((b[0][0], b[0][1]), (b[1][0], b[1][1]))
    }

    /// The tracing tolerance, metres.
    #[getter]
    fn tolerance(&self) -> f64 {
        self.r.tolerance
    }

    /// Whether a point `(u, v)` of the slice's free axes is in the workspace.
    fn contains(&self, u: f64, v: f64) -> bool {
        self.r.contains([u, v])
    }

    /// The slice's JSON document, the same bytes as `cdpr-boundary slice` writes for the same
    /// request.
    #[pyo3(signature = (pretty=false))]
    fn json(&self, pretty: bool) -> PyResult<String> {
        let opts = cb::JsonOptions {
            robot: Some(&self.robot),
            timing: false,
            method: "trace",
            pretty,
        };
        text_of(|w| cb::write_slice_json(&self.r, w, opts))
    }

    /// The slice's figure (SVG), as `cdpr-boundary slice` draws it.
    fn svg(&self) -> PyResult<String> {
        text_of(|w| cb::write_slice_svg(&self.r, w, cb::SvgOptions::default()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Slice({}, area {} m^2, {} region(s))",
            self.r.robot,
            self.r.workspace.area,
            self.r.workspace.regions.len()
        )
    }
}

/// A slice of the wrench-feasible workspace (see the package's `FeasibleSlice`).
#[pyclass(name = "FeasibleSlice", module = "cdpr_boundary._native", frozen)]
struct PyFeasibleSlice {
    s: cb::FeasibleSlice,
    controllable: Option<cb::Regions>,
    robot: cb::Robot,
}

#[pymethods]
impl PyFeasibleSlice {
    /// The feasible region's area, square metres.
    #[getter]
    fn area(&self) -> f64 {
        self.s.workspace.area
    }

    /// The regions: (outer boundary k×2, [hole boundaries]), metres in the two free axes.
    #[getter]
    #[allow(clippy::type_complexity)]
    fn regions<'py>(
        &self,
        py: Python<'py>,
    ) -> Vec<(Bound<'py, PyArray2<f64>>, Vec<Bound<'py, PyArray2<f64>>>)> {
        region_arrays(py, &self.s.workspace)
    }

    /// The facets binding along the boundary: (cables, 1-based, and side ±1).
    #[getter]
    fn facets(&self) -> Vec<(Vec<usize>, i8)> {
        self.s
            .facets
            .iter()
            .map(|f| (f.cables.clone(), f.sign))
            .collect()
    }

    /// The names of the slice's two free axes.
    #[getter]
    fn axes(&self) -> (&'static str, &'static str) {
        (self.s.axes[0].name(), self.s.axes[1].name())
    }

    /// The box in the two free axes, `((min0, max0), (min1, max1))`.
    #[getter]
    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let b = self.s.bounds;
        ((b[0][0], b[0][1]), (b[1][0], b[1][1]))
    }

    /// Whether a point `(u, v)` of the slice's free axes is feasible.
    fn contains(&self, u: f64, v: f64) -> bool {
        self.s.contains([u, v])
    }

    /// The controllable workspace's area in the same slice, when it could be computed.
    #[getter]
    fn controllable_area(&self) -> Option<f64> {
        self.controllable.as_ref().map(|c| c.area)
    }

    /// The JSON document (`method: "feasible"`), the same bytes as `cdpr-boundary slice
    /// --feasible` writes for the same request.
    #[pyo3(signature = (pretty=false))]
    fn json(&self, pretty: bool) -> PyResult<String> {
        let opts = cb::JsonOptions {
            robot: Some(&self.robot),
            timing: false,
            method: "feasible",
            pretty,
        };
        let area = self.controllable.as_ref().map(|c| c.area);
        text_of(|w| cb::write_feasible_json(&self.s, area, w, opts))
    }

    /// The figure (SVG), as `cdpr-boundary slice --feasible` draws it.
    fn svg(&self) -> PyResult<String> {
        text_of(|w| cb::write_feasible_svg(&self.s, self.controllable.as_ref(), w))
    }

    fn __repr__(&self) -> String {
        format!(
            "FeasibleSlice({}, area {} m^2, {} region(s), {} facet(s))",
            self.s.robot,
            self.s.workspace.area,
            self.s.workspace.regions.len(),
            self.s.facets.len()
        )
    }
}

/// Rows of three as a k×3 numpy array.
fn rows_array<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    rows: &[[T; 3]],
) -> Bound<'py, PyArray2<T>> {
    let flat: Vec<T> = rows.iter().flatten().copied().collect();
    match Array2::from_shape_vec((rows.len(), 3), flat) {
        Ok(a) => a.into_pyarray(py),
        // Unreachable: the length is 3 × rows by construction.
        Err(_) => PyArray2::zeros(py, [0, 3], false),
    }
}

/// A closed mesh of the 3-D workspace (see the package's `Mesh`).
#[pyclass(name = "Mesh", module = "cdpr_boundary._native", frozen)]
struct PyMesh {
    m: cb::Mesh,
    robot: cb::Robot,
}

#[pymethods]
impl PyMesh {
    /// The enclosed volume, cubic metres.
    #[getter]
    fn volume(&self) -> f64 {
        self.m.volume()
    }

    /// Vertex positions, metres, float64 k×3.
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows_array(py, &self.m.vertices)
    }

    /// Triangles as vertex indices, counter-clockwise seen from outside, uint32 t×3.
    #[getter]
    fn faces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u32>> {
        rows_array(py, &self.m.triangles)
    }

    /// Each triangle's surface: the minor's index (0-based), or −1 … −6 for the box faces xmin,
    /// xmax, ymin, ymax, zmin, zmax; int32.
    #[getter]
    fn labels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i32>> {
        let v: Vec<i32> = self.m.labels.iter().map(|l| l.code()).collect();
        v.into_pyarray(py)
    }

    /// Writes a binary STL (whole or not at all).
    fn write_stl(&self, path: PathBuf) -> PyResult<()> {
        cb::write_atomic(&path, |w| cb::write_stl(&self.m, w)).map_err(|e| py_err(&e))
    }

    /// The mesh's JSON summary, as `cdpr-boundary mesh` writes it.
    #[pyo3(signature = (pretty=false))]
    fn json(&self, pretty: bool) -> PyResult<String> {
        text_of(|w| cb::write_mesh_json(&self.m, Some(&self.robot), w, false, pretty))
    }

    fn __repr__(&self) -> String {
        format!(
            "Mesh({}, volume {} m^3, {} triangles)",
            self.m.robot,
            self.m.volume(),
            self.m.triangles.len()
        )
    }
}

/// The robots of k designs: `bases` (k·m·d values), `platforms` (m·d or k·m·d values, or none
/// for point masses), d = 2 (planar) or 3 (spatial).
fn design_robots(
    bases: &[f64],
    platforms: Option<&[f64]>,
    k: usize,
    m: usize,
    d: usize,
) -> Vec<Result<cb::Robot, cb::RobotError>> {
    let kind = match (d, platforms.is_some()) {
        (3, true) => "spatial",
        (2, true) => "planar",
        (3, false) => "point-spatial",
        _ => "point-planar",
    };
    (0..k)
        .map(|i| {
            let cables = (0..m)
                .map(|j| {
                    let b = &bases[(i * m + j) * d..(i * m + j + 1) * d];
                    let p = platforms.map(|p| {
                        let at = if p.len() == m * d { j } else { i * m + j };
                        p[at * d..(at + 1) * d].to_vec()
                    });
                    cb::CableFile {
                        base: b.to_vec(),
                        platform: p,
                        force_min: None,
                        force_max: None,
                    }
                })
                .collect();
            cb::RobotFile {
                name: format!("design-{i}"),
                kind: kind.into(),
                description: String::new(),
                bounds: None,
                cables,
            }
            .validate(&format!("design {i}"))
        })
        .collect()
}

/// The status code of a failure: 2 bad input, 3 internal (the exit codes).
fn status_of(e: &(dyn std::error::Error + 'static)) -> i8 {
    match cb::error_class(e) {
        Some(cb::ErrorClass::BadInput | cb::ErrorClass::Io) => 2,
        _ => 3,
    }
}

/// Checks the shapes of `slice_areas`/`volumes` arguments: (k, m, d).
fn design_shape(
    shape: Vec<usize>,
    bases: &[f64],
    platforms: Option<(&[f64], Vec<usize>)>,
) -> PyResult<(usize, usize, usize)> {
    let [k, m, d] = shape[..] else {
        return Err(bad(format!(
            "bases: expected an array of shape (designs, cables, 2 or 3), got {shape:?}"
        )));
    };
    if !(d == 2 || d == 3) || bases.len() != k * m * d {
        return Err(bad(format!(
            "bases: expected an array of shape (designs, cables, 2 or 3), got {shape:?}"
        )));
    }
    if let Some((_, ps)) = platforms {
        if !(ps[..] == [m, d] || ps[..] == [k, m, d]) {
            return Err(bad(format!(
                "platforms: expected shape ({m}, {d}) or ({k}, {m}, {d}), got {ps:?}"
            )));
        }
    }
    Ok((k, m, d))
}

/// Per-design values and status codes, as numpy arrays.
type Values<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<i8>>);

/// `value` of every design (without the GIL): NaN and the status code (2 or 3) where it fails.
fn per_design<'py>(
    py: Python<'py>,
    bases: &PyReadonlyArray1<'py, f64>,
    shape: Vec<usize>,
    platforms: &Option<PyReadonlyArray1<'py, f64>>,
    platform_shape: Option<Vec<usize>>,
    value: impl Fn(&cb::Robot) -> Result<f64, i8> + Send + Sync,
) -> PyResult<Values<'py>> {
    let b = bases.as_slice().map_err(|e| bad(format!("bases: {e}")))?;
    let p = match platforms {
        Some(p) => Some(p.as_slice().map_err(|e| bad(format!("platforms: {e}")))?),
        None => None,
    };
    let (k, m, d) = design_shape(shape, b, p.zip(platform_shape))?;
    let (values, status) = py.detach(|| {
        let mut values = vec![f64::NAN; k];
        let mut status = vec![0i8; k];
        for (i, robot) in design_robots(b, p, k, m, d).into_iter().enumerate() {
            match robot.map_err(|e| status_of(&e)).and_then(|r| value(&r)) {
                Ok(v) => values[i] = v,
                Err(s) => status[i] = s,
            }
        }
        (values, status)
    });
    Ok((values.into_pyarray(py), status.into_pyarray(py)))
}

/// Slice areas of k designs: `bases` flat float64 with `shape` (k, m, d), `platforms` flat with
/// `platform_shape` (m, d) or (k, m, d) or none; returns (areas, status) with NaN and 2 or 3
/// where a design fails.
#[pyfunction]
#[pyo3(signature = (bases, shape, platforms=None, platform_shape=None, *, x=None, y=None, z=None, orientation=None, bounds=None, tolerance=None))]
#[allow(clippy::too_many_arguments)]
fn slice_areas<'py>(
    py: Python<'py>,
    bases: PyReadonlyArray1<'py, f64>,
    shape: Vec<usize>,
    platforms: Option<PyReadonlyArray1<'py, f64>>,
    platform_shape: Option<Vec<usize>>,
    x: Option<f64>,
    y: Option<f64>,
    z: Option<f64>,
    orientation: Option<Vec<f64>>,
    bounds: Option<Vec<f64>>,
    tolerance: Option<f64>,
) -> PyResult<Values<'py>> {
    let axis = one_axis(x, y, z)?;
    per_design(py, &bases, shape, &platforms, platform_shape, |robot| {
        let spec = slice_spec(robot, axis, orientation.clone(), bounds.clone(), tolerance)
            .map_err(|_| 2i8)?;
        cb::compute_slice(robot, &spec)
            .map(|r| r.workspace.area)
            .map_err(|e| status_of(&e))
    })
}

/// Mesh volumes of k designs, as [`slice_areas`] (spatial kinds only).
#[pyfunction]
#[pyo3(signature = (bases, shape, platforms=None, platform_shape=None, *, orientation=None, bounds=None, tolerance=None))]
#[allow(clippy::too_many_arguments)]
fn volumes<'py>(
    py: Python<'py>,
    bases: PyReadonlyArray1<'py, f64>,
    shape: Vec<usize>,
    platforms: Option<PyReadonlyArray1<'py, f64>>,
    platform_shape: Option<Vec<usize>>,
    orientation: Option<Vec<f64>>,
    bounds: Option<Vec<f64>>,
    tolerance: Option<f64>,
) -> PyResult<Values<'py>> {
    per_design(py, &bases, shape, &platforms, platform_shape, |robot| {
        let spec =
            mesh_spec(robot, orientation.clone(), bounds.clone(), tolerance).map_err(|_| 2i8)?;
        cb::compute_mesh(robot, &spec)
            .map(|m| m.volume())
            .map_err(|e| status_of(&e))
    })
}

/// Answers JSON-lines requests as `cdpr-boundary batch` does (one line out per request line).
#[pyfunction]
#[pyo3(signature = (lines, jobs=1))]
fn batch(py: Python<'_>, lines: String, jobs: usize) -> PyResult<String> {
    let opts = cb::BatchOptions {
        jobs: jobs.max(1),
        timing: false,
    };
    let out = py.detach(|| {
        let mut out = Vec::new();
        cb::run_batch(lines.as_bytes(), &mut out, &opts, |_| {}).map(|_| out)
    });
    let out = out.map_err(|e| InternalError::new_err(e.to_string()))?;
    String::from_utf8(out).map_err(|e| InternalError::new_err(e.to_string()))
}

/// The names of the built-in robots.
#[pyfunction]
fn builtin_names() -> Vec<&'static str> {
    cb::BUILTIN_NAMES.to_vec()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRobot>()?;
    m.add_class::<PySlice>()?;
    m.add_class::<PyFeasibleSlice>()?;
    m.add_class::<PyMesh>()?;
    m.add_function(wrap_pyfunction!(slice_areas, m)?)?;
    m.add_function(wrap_pyfunction!(volumes, m)?)?;
    m.add_function(wrap_pyfunction!(batch, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_names, m)?)?;
    m.add("BadInputError", m.py().get_type::<BadInputError>())?;
    m.add("InternalError", m.py().get_type::<InternalError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
