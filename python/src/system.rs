//! `chaplygin.System`: the built-in systems of `chaplygin-systems` on a `Surface` (the
//! knife edge, the rolling disk, the rolling sphere, the dynamic extensions of the knife
//! edge and the sphere, the ball under gravity), their equations read from
//! `ControlAffine::fields` and their configuration manifold's `check`, `project` and
//! residuals, vectorised over (k, n) states. `KnifeEdge`, `RollingDisk`,
//! `RollingSphere`, `KnifeEdgeDynamic`, `RollingSphereDynamic` and `BallGravity` in
//! Python are its subclasses that only name the system.

use crate::shape::{ArrayArg, Rows, vectors};
use crate::surface::Surface;
use chaplygin_api::checked::{Vec3, from_value_at};
use chaplygin_api::output::ResidualsJson;
use chaplygin_api::state::{
    BallGravityJson, KnifeEdgeDynamicJson, KnifeEdgeJson, RollingDiskJson,
    RollingSphereDynamicJson, RollingSphereJson, START_TOLERANCE, StateJson,
};
use chaplygin_geometry::AnySurface;
use chaplygin_systems::SystemKind;
use chaplygin_systems::{
    BallGravity, ConfigurationManifold, ControlAffine, KnifeEdge, KnifeEdgeDynamic, RollingDisk,
    RollingSphere, RollingSphereDynamic, SystemError,
};
use nalgebra::Vector3;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde_json::{Map, Value};

/// One of the built-in systems on an [`AnySurface`].
enum Model {
    KnifeEdge(KnifeEdge<AnySurface>),
    RollingDisk(RollingDisk<AnySurface>),
    RollingSphere(RollingSphere<AnySurface>),
    KnifeEdgeDynamic(KnifeEdgeDynamic<AnySurface>),
    RollingSphereDynamic(RollingSphereDynamic<AnySurface>),
    BallGravity(BallGravity<AnySurface>),
}

/// Runs `$body` with `$s` the concrete system of `$model`.
macro_rules! with_model {
    ($model:expr, $s:ident => $body:expr) => {
        match $model {
            Model::KnifeEdge($s) => $body,
            Model::RollingDisk($s) => $body,
            Model::RollingSphere($s) => $body,
            Model::KnifeEdgeDynamic($s) => $body,
            Model::RollingSphereDynamic($s) => $body,
            Model::BallGravity($s) => $body,
        }
    };
}

/// A control-affine system with `M` controls.
trait Dynamics<const N: usize, const M: usize>: ControlAffine<N, M> + Sync {}
impl<const N: usize, const M: usize, S: ControlAffine<N, M> + Sync> Dynamics<N, M> for S {}

/// A configuration manifold whose rows can be checked in parallel with the GIL released.
trait Manifold<const N: usize>: ConfigurationManifold<N> + Sync {}
impl<const N: usize, S: ConfigurationManifold<N> + Sync> Manifold<N> for S {}

/// `(f(q), [g_1(q), .., g_M(q)])` for each row.
fn fields<'py, const N: usize, const M: usize, S: Dynamics<N, M>>(
    py: Python<'py>,
    s: &S,
    q: &ArrayArg<'py>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let rows = Rows::read(q, N, "q")?;
    let qs = vectors::<N>(&rows);
    let (drift, controls): (Vec<f64>, Vec<f64>) = py.detach(|| {
        let mut drift = Vec::with_capacity(qs.len() * N);
        let mut controls = Vec::with_capacity(qs.len() * M * N);
        for q in &qs {
            let f = s.fields(q);
            drift.extend_from_slice(f.drift.as_slice());
            for g in &f.controls {
                controls.extend_from_slice(g.as_slice());
            }
        }
        (drift, controls)
    });
    Ok((
        rows.shaped(py, drift, &[N])?,
        rows.shaped(py, controls, &[M, N])?,
    ))
}

/// `qdot = f(q) + sum_i g_i(q) u_i` for each row (one `q` or one `u` is used for every
/// row of the other).
fn velocity<'py, const N: usize, const M: usize, S: Dynamics<N, M>>(
    py: Python<'py>,
    s: &S,
    q: &ArrayArg<'py>,
    u: &ArrayArg<'py>,
) -> PyResult<Bound<'py, PyAny>> {
    let q_rows = Rows::read(q, N, "q")?;
    let u_rows = Rows::read(u, M, "u")?;
    let batch = match (q_rows.batch, u_rows.batch) {
        (Some(a), Some(b)) if a != b => {
            return Err(PyValueError::new_err(format!(
                "q has {a} rows and u has {b}: give as many, or one of either"
            )));
        }
        (a, b) => a.or(b),
    };
    let qs = vectors::<N>(&q_rows);
    let us = vectors::<M>(&u_rows);
    let out: Vec<f64> = py.detach(|| {
        (0..batch.unwrap_or(1))
            .flat_map(|i| {
                let q = qs.get(i).or(qs.first());
                let u = us.get(i).or(us.first());
                match (q, u) {
                    (Some(q), Some(u)) => s.velocity(q, u).as_slice().to_vec(),
                    _ => Vec::new(),
                }
            })
            .collect()
    });
    let shape = Rows {
        data: Vec::new(),
        batch,
    };
    shape.shaped(py, out, &[N])
}

/// The row index in a field path, for a batch.
fn at(rows: &Rows, i: usize, part: &str) -> String {
    match rows.batch {
        Some(_) => format!("q[{i}].{part}"),
        None => part.to_owned(),
    }
}

/// The first row that fails, with its error.
fn first_failure<const N: usize>(
    qs: &[nalgebra::SVector<f64, N>],
    f: impl Fn(&nalgebra::SVector<f64, N>) -> Result<(), SystemError> + Sync,
) -> Option<(usize, SystemError)> {
    qs.iter()
        .enumerate()
        .find_map(|(i, q)| f(q).err().map(|e| (i, e)))
}

/// Raises a systems error of row `i`, its field with the row index in a batch.
fn row_error(py: Python<'_>, rows: &Rows, i: usize, e: &SystemError) -> PyErr {
    let err = crate::errors::system(py, e);
    let part: Option<String> = err
        .value(py)
        .getattr("field")
        .and_then(|f| f.extract())
        .ok()
        .flatten();
    let field = at(rows, i, part.as_deref().unwrap_or("q"));
    match err.value(py).setattr("field", field) {
        Ok(()) => err,
        Err(e) => e,
    }
}

fn check<const N: usize, S: Manifold<N>>(
    py: Python<'_>,
    s: &S,
    q: &ArrayArg<'_>,
    tolerance: f64,
) -> PyResult<()> {
    let rows = Rows::read(q, N, "q")?;
    let qs = vectors::<N>(&rows);
    match py.detach(|| first_failure(&qs, |q| s.check(q, tolerance))) {
        None => Ok(()),
        Some((i, e)) => Err(row_error(py, &rows, i, &e)),
    }
}

fn project<'py, const N: usize, S: Manifold<N>>(
    py: Python<'py>,
    s: &S,
    q: &ArrayArg<'py>,
) -> PyResult<Bound<'py, PyAny>> {
    let rows = Rows::read(q, N, "q")?;
    let qs = vectors::<N>(&rows);
    let projected = py.detach(|| {
        qs.iter()
            .enumerate()
            .map(|(i, q)| s.project(q).map_err(|e| (i, e)))
            .collect::<Result<Vec<_>, _>>()
    });
    let projected = projected.map_err(|(i, e)| row_error(py, &rows, i, &e))?;
    let out = projected
        .iter()
        .flat_map(|q| q.as_slice().to_vec())
        .collect();
    rows.shaped(py, out, &[N])
}

fn residuals<'py, const N: usize, S: Manifold<N>>(
    py: Python<'py>,
    s: &S,
    q: &ArrayArg<'py>,
    has_frame: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let rows = Rows::read(q, N, "q")?;
    let named: Vec<ResidualsJson> = vectors::<N>(&rows)
        .iter()
        .map(|q| ResidualsJson::new(&s.residuals(q), has_frame))
        .collect();
    match (rows.batch, named.as_slice()) {
        (None, [one]) => crate::to_python(py, one),
        _ => crate::to_python(py, &named),
    }
}

/// The rows of `q` in the request format `S`.
fn state_json<'py, S: StateJson<N>, const N: usize>(
    py: Python<'py>,
    q: &ArrayArg<'py>,
) -> PyResult<Bound<'py, PyAny>> {
    let rows = Rows::read(q, N, "q")?;
    let states: Vec<S> = vectors::<N>(&rows).iter().map(S::from_state).collect();
    match (rows.batch, states.as_slice()) {
        (None, [one]) => crate::to_python(py, one),
        _ => crate::to_python(py, &states),
    }
}

/// A built-in system on a surface (the base of `KnifeEdge`, `RollingDisk`,
/// `RollingSphere`, `KnifeEdgeDynamic`, `RollingSphereDynamic` and `BallGravity`, which
/// take a `Surface` or its dict). States are ambient vectors in the order of
/// `state_names`, one (n,) or a batch (k, n).
#[pyclass(module = "chaplygin", subclass, frozen)]
pub(crate) struct System {
    model: Model,
    name: SystemKind,
    radius: Option<f64>,
    /// The surface.
    #[pyo3(get)]
    surface: Py<Surface>,
}

/// The surface argument: a `Surface`, or a dict the api reads as one.
fn surface_arg(py: Python<'_>, surface: &Bound<'_, PyAny>) -> PyResult<Py<Surface>> {
    match surface.cast::<Surface>() {
        Ok(s) => Ok(s.clone().unbind()),
        Err(_) => Py::new(py, Surface::from_spec(py, surface)?),
    }
}

impl System {
    /// The system `name` built by `build` on `surface`.
    fn build(
        py: Python<'_>,
        name: SystemKind,
        surface: &Bound<'_, PyAny>,
        radius: Option<f64>,
        build: impl FnOnce(AnySurface) -> Result<Model, SystemError>,
    ) -> PyResult<Self> {
        let surface = surface_arg(py, surface)?;
        let model =
            build(surface.get().surface.clone()).map_err(|e| crate::errors::system(py, &e))?;
        Ok(Self {
            model,
            name,
            radius,
            surface,
        })
    }
}

/// The knife edge (Chapter 3) on `surface`: state `(x, gamma)` in R^6, controls
/// `(speed, turn_rate)`.
#[pyclass(module = "chaplygin", name = "KnifeEdge", extends = System, frozen)]
pub(crate) struct KnifeEdgeSystem;

#[pymethods]
impl KnifeEdgeSystem {
    #[new]
    fn new(py: Python<'_>, surface: &Bound<'_, PyAny>) -> PyResult<PyClassInitializer<Self>> {
        let base = System::build(py, SystemKind::KnifeEdge, surface, None, |m| {
            Ok(Model::KnifeEdge(KnifeEdge::new(m)))
        })?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }
}

/// The rolling disk of `radius` with its dynamic extension (Chapter 4) on `surface`:
/// state `(x, gamma, omega_r, omega_s)` in R^8, controls `(roll_accel, steer_accel)`.
#[pyclass(module = "chaplygin", name = "RollingDisk", extends = System, frozen)]
pub(crate) struct RollingDiskSystem;

#[pymethods]
impl RollingDiskSystem {
    #[new]
    fn new(
        py: Python<'_>,
        surface: &Bound<'_, PyAny>,
        radius: f64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let base = System::build(py, SystemKind::RollingDisk, surface, Some(radius), |m| {
            RollingDisk::new(m, radius).map(Model::RollingDisk)
        })?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }
}

/// The ball of `radius` rolling on `surface` (Chapter 5): state `(x, R, gamma, sigma)`
/// in R^18 (`R` row by row), controls `(omega1, omega2)`.
#[pyclass(module = "chaplygin", name = "RollingSphere", extends = System, frozen)]
pub(crate) struct RollingSphereSystem;

#[pymethods]
impl RollingSphereSystem {
    #[new]
    fn new(
        py: Python<'_>,
        surface: &Bound<'_, PyAny>,
        radius: f64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let base = System::build(py, SystemKind::RollingSphere, surface, Some(radius), |m| {
            RollingSphere::new(m, radius).map(Model::RollingSphere)
        })?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }
}

/// The knife edge with dynamic extension (Section 3.8) on `surface`: state
/// `(x, gamma, speed, turn_rate)` in R^8, controls `(accel, turn_accel)`.
#[pyclass(module = "chaplygin", name = "KnifeEdgeDynamic", extends = System, frozen)]
pub(crate) struct KnifeEdgeDynamicSystem;

#[pymethods]
impl KnifeEdgeDynamicSystem {
    #[new]
    fn new(py: Python<'_>, surface: &Bound<'_, PyAny>) -> PyResult<PyClassInitializer<Self>> {
        let base = System::build(py, SystemKind::KnifeEdgeDynamic, surface, None, |m| {
            Ok(Model::KnifeEdgeDynamic(KnifeEdgeDynamic::new(m)))
        })?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }
}

/// The rolling sphere of `radius` with dynamic extension on `surface`: state
/// `(x, R, gamma, sigma, omega1, omega2)` in R^20, controls `(alpha1, alpha2)`.
#[pyclass(module = "chaplygin", name = "RollingSphereDynamic", extends = System, frozen)]
pub(crate) struct RollingSphereDynamicSystem;

#[pymethods]
impl RollingSphereDynamicSystem {
    #[new]
    fn new(
        py: Python<'_>,
        surface: &Bound<'_, PyAny>,
        radius: f64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let base = System::build(
            py,
            SystemKind::RollingSphereDynamic,
            surface,
            Some(radius),
            |m| RollingSphereDynamic::new(m, radius).map(Model::RollingSphereDynamic),
        )?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }
}

/// The homogeneous ball of `radius` and `mass` rolling under `gravity` (a 3-vector;
/// default `(0, 0, -9.81)`) on `surface`: state `(x, R, Omega)` in R^15, controls the world-frame torque `(torque1, torque2,
/// torque3)`, of which the tangent part acts.
#[pyclass(module = "chaplygin", name = "BallGravity", extends = System, frozen)]
pub(crate) struct BallGravitySystem;

#[pymethods]
impl BallGravitySystem {
    #[new]
    #[pyo3(signature = (surface, radius, mass = 1.0, gravity = None))]
    fn new(
        py: Python<'_>,
        surface: &Bound<'_, PyAny>,
        radius: f64,
        mass: f64,
        gravity: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let gravity = match gravity {
            None => Vector3::from(chaplygin_systems::ball_gravity::DEFAULT_GRAVITY),
            Some(g) => match g.extract::<Vec<f64>>() {
                // Finite or not: `BallGravity::new` names a NaN or an infinity itself.
                Ok(v) if v.len() == 3 => Vector3::from_column_slice(&v),
                _ => {
                    from_value_at::<Vec3>(crate::to_value(g)?, "gravity")
                        .map_err(|e| crate::api_err(py, &e))?
                        .0
                }
            },
        };
        let base = System::build(py, SystemKind::BallGravity, surface, Some(radius), |m| {
            BallGravity::new(m, radius, mass, gravity).map(Model::BallGravity)
        })?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }
}

#[pymethods]
impl System {
    /// A user system from a system file given as a dict (docs/brackets.md, "System
    /// files"; a built-in system request `{"system": ..}` works too): a `UserSystem`.
    /// Raises `RequestError` naming `spec` and the field, as `brackets` does.
    #[staticmethod]
    fn from_dict(py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<crate::user::UserSystem> {
        crate::user::from_dict(py, spec)
    }

    /// A user system from a system file: a `UserSystem`. Raises `RequestError` naming
    /// the path and the field, as `chaplygin brackets FILE` does; `OSError` when the file
    /// cannot be read.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: std::path::PathBuf) -> PyResult<crate::user::UserSystem> {
        crate::user::from_file(py, path)
    }

    /// The system's name in requests (`"knife_edge"`, `"rolling_disk"`,
    /// `"rolling_sphere"`, `"knife_edge_dynamic"`, `"rolling_sphere_dynamic"`,
    /// `"ball_gravity"`).
    #[getter]
    fn name(&self) -> &'static str {
        self.name.as_str()
    }

    /// The disk or ball radius (None for the knife edges).
    #[getter]
    fn radius(&self) -> Option<f64> {
        self.radius
    }

    /// The names of the ambient state coordinates, in the order of every state array.
    #[getter]
    fn state_names(&self) -> Vec<&'static str> {
        with_model!(&self.model, s => s.state_names().to_vec())
    }

    /// The control names, in the order of `u`.
    #[getter]
    fn control_names(&self) -> Vec<&'static str> {
        with_model!(&self.model, s => s.control_names().to_vec())
    }

    /// `dim Q`.
    #[getter]
    fn dimension(&self) -> usize {
        with_model!(&self.model, s => s.dimension())
    }

    /// Whether the system has a drift (the rolling disk, the dynamic extensions, the ball
    /// under gravity).
    #[getter]
    fn has_drift(&self) -> bool {
        with_model!(&self.model, s => s.has_drift())
    }

    /// The drift `f(q)` and the control fields `g_i(q)` of `qdot = f(q) + sum_i g_i(q) u_i`
    /// (Eq. (2.1)): shapes (n,) and (m, n), or (k, n) and (k, m, n) for k states and m
    /// controls.
    fn fields<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        with_model!(&self.model, s => fields(py, s, &q))
    }

    /// `qdot = f(q) + sum_i g_i(q) u_i`: q (n,) or (k, n), u (m,) or (k, m); shape (n,)
    /// or (k, n).
    fn velocity<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        u: ArrayArg<'py>,
    ) -> PyResult<Bound<'py, PyAny>> {
        with_model!(&self.model, s => velocity(py, s, &q, &u))
    }

    /// Returns None when every state lies on `Q` to `tolerance` (each residual at most
    /// it; default: the tolerance `simulate` checks a start to), else raises
    /// `ManifoldError` naming the first state and part that fails (`.field`,
    /// `heading` or `q[3].heading`).
    #[pyo3(signature = (q, tolerance = START_TOLERANCE))]
    fn check(&self, py: Python<'_>, q: ArrayArg<'_>, tolerance: f64) -> PyResult<()> {
        with_model!(&self.model, s => check(py, s, &q, tolerance))
    }

    /// The nearest point of `Q` (contact point by Newton onto the surface, heading and
    /// frame by projection and normalisation, attitude by polar decomposition): shape
    /// (n,) or (k, n). Raises `ManifoldError` where it fails.
    fn project<'py>(&self, py: Python<'py>, q: ArrayArg<'py>) -> PyResult<Bound<'py, PyAny>> {
        with_model!(&self.model, s => project(py, s, &q))
    }

    /// The constraint residuals by name, as `simulate` reports them (`phi`,
    /// `surface_distance`, `heading_norm`, ...): a dict, or a list of dicts for k states.
    fn residuals<'py>(&self, py: Python<'py>, q: ArrayArg<'py>) -> PyResult<Bound<'py, PyAny>> {
        let has_frame = matches!(
            self.name,
            SystemKind::RollingSphere | SystemKind::RollingSphereDynamic
        );
        with_model!(&self.model, s => residuals(py, s, &q, has_frame))
    }

    /// The state `q` (n,) in the request format of `simulate` and `track`
    /// (`{"x", "heading"}`, ...), as the command line writes states: a dict, or a list of
    /// dicts for k states. A `simulate` of it starts from `q`.
    fn state<'py>(&self, py: Python<'py>, q: ArrayArg<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.model {
            Model::KnifeEdge(_) => state_json::<KnifeEdgeJson, 6>(py, &q),
            Model::RollingDisk(_) => state_json::<RollingDiskJson, 8>(py, &q),
            Model::RollingSphere(_) => state_json::<RollingSphereJson, 18>(py, &q),
            Model::KnifeEdgeDynamic(_) => state_json::<KnifeEdgeDynamicJson, 8>(py, &q),
            Model::RollingSphereDynamic(_) => state_json::<RollingSphereDynamicJson, 20>(py, &q),
            Model::BallGravity(_) => state_json::<BallGravityJson, 15>(py, &q),
        }
    }

    /// The request fields that name this system: `{"system", "surface"}`,
    /// `"disk_radius"` or `"ball_radius"`, and the ball under gravity's `"mass"` and
    /// `"gravity"`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut map = Map::new();
        map.insert("system".to_owned(), Value::from(self.name.as_str()));
        map.insert("surface".to_owned(), self.surface.get().spec().clone());
        let key = match self.name {
            SystemKind::RollingDisk => Some("disk_radius"),
            SystemKind::RollingSphere
            | SystemKind::RollingSphereDynamic
            | SystemKind::BallGravity => Some("ball_radius"),
            SystemKind::KnifeEdge | SystemKind::KnifeEdgeDynamic => None,
        };
        if let (Some(key), Some(r)) = (key, self.radius) {
            map.insert(key.to_owned(), Value::from(r));
        }
        if let Model::BallGravity(ball) = &self.model {
            map.insert("mass".to_owned(), Value::from(ball.mass()));
            let g: Vec<Value> = ball.gravity().iter().copied().map(Value::from).collect();
            map.insert("gravity".to_owned(), Value::Array(g));
        }
        crate::to_python(py, &Value::Object(map))
    }

    fn __repr__(&self) -> String {
        let surface = self.surface.get().spec().to_string();
        match self.radius {
            Some(r) => format!("System({}, {surface}, radius={r})", self.name.as_str()),
            None => format!("System({}, {surface})", self.name.as_str()),
        }
    }
}

/// Adds the classes to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<System>()?;
    m.add_class::<crate::user::UserSystem>()?;
    m.add_class::<KnifeEdgeSystem>()?;
    m.add_class::<RollingDiskSystem>()?;
    m.add_class::<RollingSphereSystem>()?;
    m.add_class::<KnifeEdgeDynamicSystem>()?;
    m.add_class::<RollingSphereDynamicSystem>()?;
    m.add_class::<BallGravitySystem>()?;
    Ok(())
}
