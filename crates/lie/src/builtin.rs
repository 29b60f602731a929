//! The built-in systems on the built-in surfaces (and on an implicit surface given as a
//! formula), traced into [`SymbolicSystem`]s, with seeded samplers of configurations on
//! `Q` for the audit.
//!
//! Sampling is geometry's ([`chaplygin_geometry::sample`]): the contact point by
//! [`PointSampler`] (area-uniform closed forms on the built-in surfaces, Newton
//! projection of box samples only on a formula surface), headings uniform on the unit
//! circle of `T_x M` ([`sample_unit_tangent`]; on the torus and the sphere perpendicular
//! to the normal of the drawn angles,
//! [`PointSampler::for_points_and_tangents_from_draws`]), the ball's frame `(gamma, n x gamma)`
//! with `gamma` so drawn, attitudes Haar on SO(3) ([`sample_rotation`]); the rolling
//! disk's rates are 0 in one sample of four (an equilibrium) and else uniform in
//! `[-1, 1)^2`. Sample `i` of a sweep seeded `seed` draws from its own SplitMix64
//! ([`sample_rng`]) seeded by [`sample_seed`]`(seed, i)`, so a sample is a function of
//! `(seed, i)` alone: it does not depend on threads or shards.

use crate::field::SymbolicSystem;
pub use chaplygin_geometry::SurfaceSpec;
use chaplygin_geometry::sample::{
    PointSampler, SamplerError, sample_rotation, sample_tangent_frame,
};
pub use chaplygin_geometry::sample::{SampleRng, SampleSeeds, sample_rng, sample_seed};
use chaplygin_geometry::{FormulaError, GeometryError, Surface, SurfaceSpecError, SurfaceVisitor};
use chaplygin_systems::{
    KnifeEdge, KnifeEdgeDynamic, KnifeEdgeSigma, RollingDisk, RollingSphere, RollingSphereAttitude,
    RollingSphereDynamic, SystemError, SystemKind,
};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use std::sync::Arc;
use thiserror::Error;

/// Errors building a built-in system.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum BuiltinError {
    /// An invalid surface parameter.
    #[error("surface: {0}")]
    Geometry(#[from] GeometryError),
    /// An invalid system parameter.
    #[error("system: {0}")]
    System(#[from] SystemError),
    /// The implicit surface formula is not a surface (it does not parse, or is
    /// constant).
    #[error("surface.phi: {0}")]
    Phi(FormulaError),
    /// A system without the formulation asked for (a [`BuiltinSystem`] built by hand
    /// rather than from [`BuiltinSystem::all`]).
    #[error("{0} has no formulation {1:?}")]
    NoFormulation(SystemKind, Formulation),
    /// An implicit surface without the box its samples are drawn from.
    #[error(
        "surface.sample_box: missing; an implicit surface needs [[lo, hi], [lo, hi], [lo, hi]], the box sampled points are drawn from before projection onto M"
    )]
    NoSampleBox,
}

impl From<SurfaceSpecError> for BuiltinError {
    fn from(e: SurfaceSpecError) -> Self {
        match e {
            SurfaceSpecError::Geometry(e) => Self::Geometry(e),
            SurfaceSpecError::Phi(e) => Self::Phi(e),
        }
    }
}

/// The state a built-in system is analysed in. The system itself is a
/// [`SystemKind`] (the one name of each built-in system); a formulation says which of
/// its equivalent descriptions the brackets are taken in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Formulation {
    /// The state the system is integrated in (`simulate`'s state): the knife edge's
    /// `(x, gamma)`, the rolling disk's `(x, gamma, omega_r, omega_s)`, the rolling
    /// sphere's `(x, R, gamma, sigma)` (with the transported frame, `dim Q = 6`).
    State,
    /// The knife edge in its sigma form (3.4)-(3.5): the turning rate as a state
    /// (`dim Q = 4`, with drift).
    Sigma,
    /// The rolling sphere on `M x SO(3)` without the frame (`dim Q = 5`,
    /// [`RollingSphereAttitude`]).
    Attitude,
    /// The dynamic extension of the integrated state: its velocities (the kinematic
    /// controls) as states, the accelerations as controls
    /// ([`DynamicExtension`](chaplygin_systems::DynamicExtension): the knife edge's
    /// `(x, gamma, V, omega)`, `dim Q = 5`; the framed ball's
    /// `(x, R, gamma, sigma, omega1, omega2)`, `dim Q = 8`).
    Dynamic,
}

impl Formulation {
    /// Every formulation.
    pub const ALL: [Self; 4] = [Self::State, Self::Sigma, Self::Attitude, Self::Dynamic];
}

/// A built-in system as the audit, `brackets` and `stlc` name it: a [`SystemKind`] in
/// one of its [`Formulation`]s. The names are those of [`SystemKind::as_str`] for the
/// integrated state, except that `rolling_sphere` names the ball on `M x SO(3)` (the
/// audit's ball since its first report) and `rolling_sphere_framed` the ball with its
/// frame; `knife_edge_sigma` is the sigma form; `knife_edge_dynamic` and
/// `rolling_sphere_dynamic` are the [`Formulation::Dynamic`] of the knife edge and the
/// framed ball (the kinds [`SystemKind::KnifeEdgeDynamic`] and
/// [`SystemKind::RollingSphereDynamic`] name no built-in here, so that no name is listed
/// twice, and [`SystemKind::BallGravity`] is not analysed).
///
/// ```
/// use chaplygin_lie::builtin::{BuiltinSystem, Formulation};
/// use chaplygin_systems::SystemKind;
/// let ball: BuiltinSystem = "rolling_sphere".parse().unwrap();
/// assert_eq!((ball.kind, ball.formulation), (SystemKind::RollingSphere, Formulation::Attitude));
/// assert_eq!(BuiltinSystem::KNIFE_EDGE_SIGMA.name(), "knife_edge_sigma");
/// assert!("rolling_cube".parse::<BuiltinSystem>().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct BuiltinSystem {
    /// The system.
    pub kind: SystemKind,
    /// The state it is analysed in.
    pub formulation: Formulation,
}

impl BuiltinSystem {
    /// `knife_edge`.
    pub const KNIFE_EDGE: Self = Self::of(SystemKind::KnifeEdge, Formulation::State);
    /// `knife_edge_sigma`.
    pub const KNIFE_EDGE_SIGMA: Self = Self::of(SystemKind::KnifeEdge, Formulation::Sigma);
    /// `rolling_disk`.
    pub const ROLLING_DISK: Self = Self::of(SystemKind::RollingDisk, Formulation::State);
    /// `rolling_sphere`: on `M x SO(3)`.
    pub const ROLLING_SPHERE: Self = Self::of(SystemKind::RollingSphere, Formulation::Attitude);
    /// `rolling_sphere_framed`: with the transported frame.
    pub const ROLLING_SPHERE_FRAMED: Self = Self::of(SystemKind::RollingSphere, Formulation::State);
    /// `knife_edge_dynamic`: the knife edge with dynamic extension.
    pub const KNIFE_EDGE_DYNAMIC: Self = Self::of(SystemKind::KnifeEdge, Formulation::Dynamic);
    /// `rolling_sphere_dynamic`: the framed ball with dynamic extension.
    pub const ROLLING_SPHERE_DYNAMIC: Self =
        Self::of(SystemKind::RollingSphere, Formulation::Dynamic);

    const fn of(kind: SystemKind, formulation: Formulation) -> Self {
        Self { kind, formulation }
    }

    /// The name of `kind` in `formulation`, `None` where it has no such formulation.
    fn name_of(kind: SystemKind, formulation: Formulation) -> Option<&'static str> {
        use Formulation::{Attitude, Dynamic, Sigma, State};
        match (kind, formulation) {
            // The dynamic extensions are analysed as the `Dynamic` formulation of the
            // system they extend (one name each); the ball under gravity is not a
            // built-in of the analysis.
            (
                SystemKind::KnifeEdgeDynamic
                | SystemKind::RollingSphereDynamic
                | SystemKind::BallGravity,
                _,
            ) => None,
            (SystemKind::KnifeEdge, Dynamic) => Some("knife_edge_dynamic"),
            (SystemKind::RollingSphere, Dynamic) => Some("rolling_sphere_dynamic"),
            (SystemKind::RollingSphere, Attitude) => Some("rolling_sphere"),
            (SystemKind::RollingSphere, State) => Some("rolling_sphere_framed"),
            (SystemKind::KnifeEdge, Sigma) => Some("knife_edge_sigma"),
            (kind, State) => Some(kind.as_str()),
            _ => None,
        }
    }

    /// Every built-in system, by name.
    pub fn all() -> Vec<Self> {
        let mut all: Vec<Self> = SystemKind::ALL
            .iter()
            .flat_map(|&kind| Formulation::ALL.map(|f| Self::of(kind, f)))
            .filter(|s| Self::name_of(s.kind, s.formulation).is_some())
            .collect();
        all.sort_by_key(|s| s.name());
        all
    }

    /// The name in requests and reports (`knife_edge_sigma`).
    pub fn name(self) -> &'static str {
        Self::name_of(self.kind, self.formulation).unwrap_or("unnamed")
    }
}

impl fmt::Display for BuiltinSystem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for BuiltinSystem {
    type Err = String;

    /// A name of [`BuiltinSystem::all`]; an unknown one is refused with the list, and a
    /// system that `simulate` knows but that has no bracket formulation says so.
    fn from_str(text: &str) -> Result<Self, String> {
        let all = Self::all();
        all.iter()
            .find(|s| s.name() == text)
            .copied()
            .ok_or_else(|| {
                let names: Vec<&str> = all.iter().map(|s| s.name()).collect();
                let known = names.join(", ");
                match SystemKind::ALL.iter().any(|k| k.as_str() == text) {
                    true => format!(
                        "`{text}` has no bracket formulation (it can be simulated, not audited; \
                         systems with one: {known})"
                    ),
                    false => format!("unknown system `{text}` (known: {known})"),
                }
            })
    }
}

impl TryFrom<String> for BuiltinSystem {
    type Error = String;
    fn try_from(text: String) -> Result<Self, String> {
        text.parse()
    }
}

impl From<BuiltinSystem> for String {
    fn from(s: BuiltinSystem) -> Self {
        s.name().to_owned()
    }
}

/// The disk radius `r` of the rolling disk when a request gives none.
pub const DEFAULT_DISK_RADIUS: f64 = 0.25;

/// The ball radius `r_s` of the rolling sphere when a request gives none.
pub const DEFAULT_BALL_RADIUS: f64 = 0.5;

/// What to build: a built-in system on a surface, with its parameters. The JSON form of
/// this request, with its checks, is `chaplygin_api`'s.
#[derive(Debug, Clone, PartialEq)]
pub struct BuiltinRequest {
    /// The system.
    pub system: BuiltinSystem,
    /// The surface.
    pub surface: SurfaceSpec,
    /// The disk radius `r` (rolling disk; default [`DEFAULT_DISK_RADIUS`]).
    pub disk_radius: Option<f64>,
    /// The ball radius `r_s` (rolling sphere; default [`DEFAULT_BALL_RADIUS`]).
    pub ball_radius: Option<f64>,
    /// Bracket depth for this system (default: 1 knife edge, 3 disk, 2 sphere, 3 framed
    /// sphere, 3 knife edge with dynamic extension, 5 sphere with dynamic extension).
    pub depth: Option<usize>,
}

/// Draws a sample state from a per-sample seed ([`sample_seed`]), written into a buffer
/// so that a sweep allocates nothing per sample; the built-in systems draw a chunk of
/// seeds at once ([`sample_chunk`](Self::sample_chunk)), each state bit for bit the one
/// its seed gives alone.
#[derive(Clone)]
pub struct Sampler(Draw);

#[derive(Clone)]
enum Draw {
    /// One seed at a time.
    One(Arc<DrawOne>),
    /// A chunk of seeds at once: fills a [`Chunk`] of states of the given length.
    Chunk(usize, Arc<DrawChunk>),
}

/// Appends the state of a seed to the buffer; `false` where none could be drawn.
type DrawOne = dyn Fn(u64, &mut Vec<f64>) -> bool + Send + Sync;

/// Fills the states of a chunk.
type DrawChunk = dyn Fn(&mut Chunk) + Send + Sync;

/// The samples of a chunk being drawn: their generators, their states (row by row,
/// `width` values each, `filled` of them drawn so far; the rows are allocated by the
/// first values written, zeros where nothing is drawn), the column of the contact points
/// in the rows, and which samples could be drawn (a failed sample draws nothing more).
struct Chunk {
    width: usize,
    filled: usize,
    rngs: Vec<SampleRng>,
    rows: Vec<f64>,
    ok: Vec<bool>,
    /// The first of the contact points' three columns, once drawn.
    x_column: Option<usize>,
}

impl Chunk {
    fn new(width: usize, seeds: impl ExactSizeIterator<Item = u64>) -> Self {
        let rngs: Vec<SampleRng> = seeds.map(sample_rng).collect();
        Self {
            width,
            filled: 0,
            ok: vec![true; rngs.len()],
            rngs,
            rows: Vec::new(),
            x_column: None,
        }
    }

    /// The rows, all zeros, where no values were written yet.
    fn zeroed_rows(&mut self) {
        if self.rows.is_empty() {
            self.rows = vec![0.0; self.width * self.ok.len()];
        }
    }

    /// The first values of every row, from `values` (`None`: the sample failed, its row
    /// zeros), the rest of each row zeros: the rows written in one pass, not zeroed first
    /// (as [`put`](Self::put) on zeroed rows would write them). `false`, nothing written,
    /// where the rows are written already or `W` values do not fit a row.
    fn first_columns<const W: usize>(
        &mut self,
        values: impl Iterator<Item = Option<[f64; W]>>,
    ) -> bool {
        if !self.rows.is_empty() || self.filled != 0 || W > self.width {
            return false;
        }
        let pad = [0.0; 8];
        let rest = self.width - W;
        self.rows.reserve_exact(self.width * self.ok.len());
        for (ok, v) in self.ok.iter_mut().zip(values) {
            match v {
                Some(v) => self.rows.extend_from_slice(&v),
                None => {
                    *ok = false;
                    self.rows.extend_from_slice(&[0.0; W]);
                }
            }
            match pad.get(..rest) {
                Some(pad) => self.rows.extend_from_slice(pad),
                None => self.rows.extend(std::iter::repeat_n(0.0, rest)),
            }
        }
        // Rows of samples `values` did not reach: zeros, as on zeroed rows.
        self.rows.resize(self.width * self.ok.len(), 0.0);
        true
    }

    /// Writes `values` as the next columns of row `i`, or marks the sample failed (where
    /// the values do not fit the state).
    fn put(&mut self, i: usize, values: &[f64]) {
        let at = i * self.width + self.filled;
        let fits = self.filled + values.len() <= self.width;
        match self.rows.get_mut(at..at + values.len()) {
            Some(row) if fits => row.copy_from_slice(values),
            _ => self.fail(i),
        }
    }

    fn fail(&mut self, i: usize) {
        if let Some(ok) = self.ok.get_mut(i) {
            *ok = false;
        }
    }

    /// The contact points of `points`, lane by lane ([`PointSampler::points`]), and with
    /// `heading` a unit tangent at each, drawn after it, perpendicular to the normal of
    /// the draws ([`PointSampler::for_points_and_tangents_from_draws`]: on rows not
    /// written yet, written straight into them).
    fn points(&mut self, points: &PointSampler, heading: bool) {
        self.x_column = Some(self.filled);
        if heading {
            if self.rows.is_empty() && self.filled == 0 && self.width >= 6 {
                let (width, samples) = (self.width, self.ok.len());
                let (rows, ok) = (&mut self.rows, &mut self.ok);
                rows.reserve_exact(width * samples);
                let pad = [0.0; 8];
                points.for_points_and_tangents_from_draws(&mut self.rngs, |i, drawn| {
                    match drawn {
                        Some([x, t]) => rows.extend_from_slice(&[x.x, x.y, x.z, t.x, t.y, t.z]),
                        None => {
                            if let Some(ok) = ok.get_mut(i) {
                                *ok = false;
                            }
                            rows.extend_from_slice(&[0.0; 6]);
                        }
                    }
                    match pad.get(..width - 6) {
                        Some(pad) => rows.extend_from_slice(pad),
                        None => rows.extend(std::iter::repeat_n(0.0, width - 6)),
                    }
                });
                // Rows of samples without a generator: zeros, as on zeroed rows.
                rows.resize(width * samples, 0.0);
            } else {
                let mut drawn = Vec::with_capacity(self.ok.len());
                points.for_points_and_tangents_from_draws(&mut self.rngs, |_, d| drawn.push(d));
                self.zeroed_rows();
                for (i, d) in drawn.iter().enumerate() {
                    match d {
                        Some([x, t]) => self.put(i, &[x.x, x.y, x.z, t.x, t.y, t.z]),
                        None => self.fail(i),
                    }
                }
            }
            self.filled += 6;
        } else {
            let x = points.points(&mut self.rngs);
            if !self.first_columns(x.iter().map(|x| x.map(|x| [x.x, x.y, x.z]))) {
                self.zeroed_rows();
                for (i, x) in x.iter().enumerate() {
                    match x {
                        Some(x) => self.put(i, x.as_slice()),
                        None => self.fail(i),
                    }
                }
            }
            self.filled += 3;
        }
    }

    /// Contact point `i`, read from its row; `None` where the points were not drawn.
    fn x_at(&self, i: usize) -> Option<nalgebra::Vector3<f64>> {
        let at = i * self.width + self.x_column?;
        match self.rows.get(at..at + 3)? {
            &[x1, x2, x3] => Some(nalgebra::Vector3::new(x1, x2, x3)),
            _ => None,
        }
    }

    /// `width` more values of every sample still drawn, by `draw` at its contact point
    /// and from its generator, one sample after another.
    fn each<const W: usize>(
        &mut self,
        draw: impl Fn(&nalgebra::Vector3<f64>, &mut SampleRng) -> Option<[f64; W]>,
    ) {
        self.zeroed_rows();
        for i in 0..self.ok.len() {
            let x = self.x_at(i);
            let (Some(true), Some(x), Some(rng)) =
                (self.ok.get(i).copied(), x, self.rngs.get_mut(i))
            else {
                continue;
            };
            match draw(&x, rng) {
                Some(values) => self.put(i, &values),
                None => self.fail(i),
            }
        }
        self.filled += W;
    }
}

impl Sampler {
    /// The sampler that appends the state of `seed` to its buffer and returns `true`, or
    /// returns `false` where it cannot draw one (a projection onto `Q` that failed).
    pub fn new(draw: impl Fn(u64, &mut Vec<f64>) -> bool + Send + Sync + 'static) -> Self {
        Self(Draw::One(Arc::new(draw)))
    }

    /// The sampler of states of `width` values that `draw` fills a chunk of.
    fn chunked(width: usize, draw: impl Fn(&mut Chunk) + Send + Sync + 'static) -> Self {
        Self(Draw::Chunk(width, Arc::new(draw)))
    }

    /// Appends the state of `seed` to `out`; `false`, with `out` as it was, where none
    /// could be drawn.
    pub fn sample_into(&self, seed: u64, out: &mut Vec<f64>) -> bool {
        let len = out.len();
        let drawn = match &self.0 {
            Draw::One(draw) => draw(seed, out),
            Draw::Chunk(width, _) => {
                let mut drawn = Vec::with_capacity(1);
                self.sample_chunk(*width, &[seed], out, &mut drawn);
                drawn.first() == Some(&true)
            }
        };
        if !drawn {
            out.truncate(len);
        }
        drawn
    }

    /// The state of `seed`; `None` where none could be drawn.
    pub fn sample(&self, seed: u64) -> Option<Vec<f64>> {
        let mut q = Vec::new();
        self.sample_into(seed, &mut q).then_some(q)
    }

    /// Appends the states of `width` values of `seeds` that could be drawn to `out`, in
    /// order, and to `drawn` one entry per seed, whether it was (a state of another
    /// length counts as not drawn). Each state is, bit for bit,
    /// [`sample_into`](Self::sample_into)'s for its seed.
    pub fn sample_chunk(
        &self,
        width: usize,
        seeds: &[u64],
        out: &mut Vec<f64>,
        drawn: &mut Vec<bool>,
    ) {
        self.sample_seeds(width, seeds.iter().copied(), out, drawn);
    }

    /// [`sample_chunk`](Self::sample_chunk) of the seeds `seeds.of(i)` of the samples `i`
    /// of `range` (a sweep's samples `range`), without a vector of the seeds.
    pub fn sample_range(
        &self,
        width: usize,
        seeds: SampleSeeds,
        range: std::ops::Range<usize>,
        out: &mut Vec<f64>,
        drawn: &mut Vec<bool>,
    ) {
        self.sample_seeds(width, range.map(|i| seeds.of(i as u64)), out, drawn);
    }

    fn sample_seeds(
        &self,
        width: usize,
        seeds: impl ExactSizeIterator<Item = u64>,
        out: &mut Vec<f64>,
        drawn: &mut Vec<bool>,
    ) {
        match &self.0 {
            Draw::Chunk(w, draw) if *w == width => {
                let mut chunk = Chunk::new(width, seeds);
                draw(&mut chunk);
                chunk.zeroed_rows();
                drawn.extend_from_slice(&chunk.ok);
                // Every sample drawn into an empty buffer: the rows are the buffer.
                if out.is_empty() && chunk.ok.iter().all(|ok| *ok) {
                    *out = chunk.rows;
                    return;
                }
                let rows = chunk.rows.chunks_exact(width.max(1));
                for (ok, row) in chunk.ok.iter().zip(rows) {
                    if *ok {
                        out.extend_from_slice(row);
                    }
                }
            }
            Draw::Chunk(..) => drawn.extend(std::iter::repeat_n(false, seeds.len())),
            Draw::One(_) => {
                for seed in seeds {
                    let before = out.len();
                    let ok = self.sample_into(seed, out) && out.len() == before + width;
                    if !ok {
                        out.truncate(before);
                    }
                    drawn.push(ok);
                }
            }
        }
    }
}

/// A built-in system, traced, with its sampler.
#[derive(Clone)]
pub struct Built {
    /// The system name (`knife_edge`).
    pub system: String,
    /// The surface label (`torus(R=2, r=1)`).
    pub surface: String,
    /// The system's own parameters with the values used (`disk_radius`, `ball_radius`, a
    /// system file's `parameters`), by name; the surface's are in its spec.
    pub parameters: Vec<(String, f64)>,
    /// The traced system.
    pub symbolic: SymbolicSystem,
    /// The default bracket depth.
    pub depth: usize,
    /// The configuration sampler.
    pub sampler: Sampler,
}

impl std::fmt::Debug for Built {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Built({} on {})", self.system, self.surface)
    }
}

impl From<SamplerError> for BuiltinError {
    fn from(e: SamplerError) -> Self {
        match e {
            SamplerError::Spec(e) => e.into(),
            _ => Self::NoSampleBox,
        }
    }
}

/// A sampler of states of `width` values drawing `x` from `points` (and with `heading` a
/// unit tangent there), then the rest of the state by `rest`, a chunk at a time.
fn sampler(
    width: usize,
    points: PointSampler,
    heading: bool,
    rest: impl Fn(&mut Chunk) + Send + Sync + 'static,
) -> Sampler {
    Sampler::chunked(width, move |chunk| {
        chunk.points(&points, heading);
        rest(chunk);
    })
}

/// The two rates of a dynamic extension: one sample in four at rest (an equilibrium), the
/// others uniform in `[-1, 1)^2`.
fn rates<R: Rng + ?Sized>(rng: &mut R) -> [f64; 2] {
    if rng.random::<f64>() < 0.25 {
        [0.0, 0.0]
    } else {
        [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]
    }
}

/// A rotation Haar on SO(3), column-major.
fn rotation<R: Rng + ?Sized>(rng: &mut R) -> [f64; 9] {
    let r = sample_rotation(rng);
    std::array::from_fn(|i| r.as_slice().get(i).copied().unwrap_or(0.0))
}

/// The framed ball's `(R, gamma, sigma)` at the contact points of `m`: `R` Haar on
/// SO(3), the frame uniform on the tangent circle.
fn attitude_and_frame<M: Surface>(m: &M, chunk: &mut Chunk) {
    chunk.each(|_, rng| Some(rotation(rng)));
    chunk.each(|x, rng| {
        let [g, s] = sample_tangent_frame(m, x, rng).ok()?;
        Some([g.x, g.y, g.z, s.x, s.y, s.z])
    });
}

fn build_on<M: Surface + Clone + 'static>(
    request: &BuiltinRequest,
    surface: M,
    label: String,
    points: PointSampler,
) -> Result<Built, BuiltinError> {
    let system = request.system;
    let name = system.name();
    let disk_radius = request.disk_radius.unwrap_or(DEFAULT_DISK_RADIUS);
    let ball_radius = request.ball_radius.unwrap_or(DEFAULT_BALL_RADIUS);
    let parameters = match system.kind {
        SystemKind::RollingDisk => vec![("disk_radius".to_string(), disk_radius)],
        SystemKind::RollingSphere | SystemKind::RollingSphereDynamic | SystemKind::BallGravity => {
            vec![("ball_radius".to_string(), ball_radius)]
        }
        SystemKind::KnifeEdge | SystemKind::KnifeEdgeDynamic => Vec::new(),
    };
    let with = |symbolic: SymbolicSystem, depth: usize, sampler: Sampler| Built {
        system: name.to_string(),
        surface: label.clone(),
        parameters: parameters.clone(),
        depth: request.depth.unwrap_or(depth),
        symbolic,
        sampler,
    };
    let title = format!("{name} on {label}");
    let width = |symbolic: &SymbolicSystem| symbolic.state.len();
    use Formulation::{Attitude, Dynamic, Sigma, State};
    Ok(match (system.kind, system.formulation) {
        (SystemKind::KnifeEdge, State) => {
            let symbolic = SymbolicSystem::trace(&title, &KnifeEdge::new(surface));
            let n = width(&symbolic);
            with(symbolic, 1, sampler(n, points, true, |_| {}))
        }
        (SystemKind::KnifeEdge, Sigma) => {
            let symbolic = SymbolicSystem::trace(&title, &KnifeEdgeSigma::new(surface));
            let n = width(&symbolic);
            with(symbolic, 1, sampler(n, points, true, |_| {}))
        }
        (SystemKind::RollingDisk, State) => {
            let symbolic = SymbolicSystem::trace(&title, &RollingDisk::new(surface, disk_radius)?);
            let n = width(&symbolic);
            let moving = |c: &mut Chunk| c.each(|_, rng| Some(rates(rng)));
            with(symbolic, 3, sampler(n, points, true, moving))
        }
        (SystemKind::RollingSphere, Attitude) => {
            let symbolic =
                SymbolicSystem::trace(&title, &RollingSphereAttitude::new(surface, ball_radius)?);
            let n = width(&symbolic);
            let attitude = |c: &mut Chunk| c.each(|_, rng| Some(rotation(rng)));
            with(symbolic, 2, sampler(n, points, false, attitude))
        }
        (SystemKind::RollingSphere, State) => {
            let symbolic =
                SymbolicSystem::trace(&title, &RollingSphere::new(surface.clone(), ball_radius)?);
            let n = width(&symbolic);
            let framed = move |c: &mut Chunk| attitude_and_frame(&surface, c);
            with(symbolic, 3, sampler(n, points, false, framed))
        }
        (SystemKind::KnifeEdge, Dynamic) => {
            let symbolic = SymbolicSystem::trace(&title, &KnifeEdgeDynamic::new(surface));
            let n = width(&symbolic);
            let moving = |c: &mut Chunk| c.each(|_, rng| Some(rates(rng)));
            // At rest [[g1, f], [g2, f]] (length 4) is the kinematic [g1, g2].
            with(symbolic, 3, sampler(n, points, true, moving))
        }
        (SystemKind::RollingSphere, Dynamic) => {
            let symbolic = SymbolicSystem::trace(
                &title,
                &RollingSphereDynamic::new(surface.clone(), ball_radius)?,
            );
            let n = width(&symbolic);
            let rolling = move |c: &mut Chunk| {
                attitude_and_frame(&surface, c);
                c.each(|_, rng| Some(rates(rng)));
            };
            // At rest the framed ball's brackets appear at twice their length.
            with(symbolic, 5, sampler(n, points, false, rolling))
        }
        // `BuiltinSystem`s are made only from `BuiltinSystem::all`, which names none of
        // these.
        (SystemKind::RollingDisk, Dynamic)
        | (SystemKind::KnifeEdge | SystemKind::RollingDisk, Attitude)
        | (SystemKind::RollingDisk | SystemKind::RollingSphere, Sigma)
        | (
            SystemKind::KnifeEdgeDynamic
            | SystemKind::RollingSphereDynamic
            | SystemKind::BallGravity,
            _,
        ) => {
            return Err(BuiltinError::NoFormulation(system.kind, system.formulation));
        }
    })
}

/// [`build_on`] on the concrete surface inside an `AnySurface`.
struct BuildOn<'a> {
    request: &'a BuiltinRequest,
    label: String,
    points: PointSampler,
}

impl SurfaceVisitor for BuildOn<'_> {
    type Output = Result<Built, BuiltinError>;
    fn visit<M: Surface + Clone + 'static>(self, surface: &M) -> Self::Output {
        build_on(self.request, surface.clone(), self.label, self.points)
    }
}

/// Builds (traces) a built-in system on its surface, with its sampler.
///
/// # Errors
/// [`BuiltinError::Geometry`] / [`BuiltinError::Phi`] for a surface that does not build,
/// [`BuiltinError::NoSampleBox`] for an implicit surface without `sample_box`, and the
/// system's own errors.
pub fn build(request: &BuiltinRequest) -> Result<Built, BuiltinError> {
    let s = &request.surface;
    let points = PointSampler::new(s)?;
    let surface = points.surface().clone();
    surface.visit(BuildOn {
        request,
        label: s.label(),
        points,
    })
}

/// The default audit set: the knife edge, the rolling disk and the knife edge with dynamic
/// extension on the plane, sphere, hyperboloid, torus and ellipsoid; the rolling sphere
/// with dynamic extension on the plane (rank 7 of 8: the transported frame is constant
/// there); the rolling sphere on the plane and on spheres with radius ratios 2 and 1
/// (equal radii: not controllable, which the audit must show).
pub fn default_requests() -> Vec<BuiltinRequest> {
    let surfaces = [
        SurfaceSpec::plane(),
        SurfaceSpec::sphere(1.0),
        SurfaceSpec::Hyperboloid { waist: 1.0 },
        SurfaceSpec::Torus {
            major_radius: 2.0,
            minor_radius: 1.0,
        },
        SurfaceSpec::Ellipsoid {
            semi_axes: [2.0, 1.0, 0.5],
        },
    ];
    let mut out = Vec::new();
    for system in [
        BuiltinSystem::KNIFE_EDGE,
        BuiltinSystem::ROLLING_DISK,
        BuiltinSystem::KNIFE_EDGE_DYNAMIC,
    ] {
        for surface in &surfaces {
            out.push(BuiltinRequest {
                system,
                surface: surface.clone(),
                disk_radius: (system == BuiltinSystem::ROLLING_DISK).then_some(DEFAULT_DISK_RADIUS),
                ball_radius: None,
                depth: None,
            });
        }
    }
    // On the plane only: on a sphere the depth-5 brackets take seconds to build.
    out.push(BuiltinRequest {
        system: BuiltinSystem::ROLLING_SPHERE_DYNAMIC,
        surface: SurfaceSpec::plane(),
        disk_radius: None,
        ball_radius: Some(DEFAULT_BALL_RADIUS),
        depth: None,
    });
    for (surface, ball) in [
        (SurfaceSpec::plane(), 0.5),
        (SurfaceSpec::sphere(1.0), 0.5),
        (SurfaceSpec::sphere(1.0), 1.0),
    ] {
        out.push(BuiltinRequest {
            system: BuiltinSystem::ROLLING_SPHERE,
            surface,
            disk_radius: None,
            ball_radius: Some(ball),
            depth: None,
        });
    }
    out
}

/// The default set and the two other formulations (the knife edge's sigma form and the
/// framed ball) on the unit sphere: every built-in formulation once, what the kernel
/// tests run on.
#[cfg(test)]
pub(crate) fn every_formulation() -> Vec<BuiltinRequest> {
    let mut requests = default_requests();
    for system in [
        BuiltinSystem::KNIFE_EDGE_SIGMA,
        BuiltinSystem::ROLLING_SPHERE_FRAMED,
    ] {
        requests.push(BuiltinRequest {
            system,
            surface: SurfaceSpec::sphere(1.0),
            disk_radius: None,
            ball_radius: None,
            depth: None,
        });
    }
    requests
}

#[cfg(test)]
mod names {
    use super::*;

    /// Every built-in has one name, each name one built-in, and every name parses back.
    #[test]
    fn every_name_once() {
        let all = BuiltinSystem::all();
        let mut names: Vec<&str> = all.iter().map(|s| s.name()).collect();
        assert_eq!(names.len(), 7);
        for s in &all {
            assert_eq!(s.name().parse::<BuiltinSystem>(), Ok(*s));
        }
        names.dedup();
        assert_eq!(names.len(), all.len(), "{names:?}");
        assert!(!names.contains(&"unnamed") && !names.contains(&"ball_gravity"));
    }
}

#[cfg(test)]
mod chunks {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::audit::sample_key;

    /// A chunk of seeds drawn at once gives, on every built-in formulation (and a formula
    /// surface, drawn one seed at a time inside), bit for bit the states of its seeds
    /// drawn alone, and a width that is not the state's draws nothing.
    #[test]
    fn a_chunk_is_its_seeds_drawn_alone() {
        let mut requests = every_formulation();
        requests.push(BuiltinRequest {
            system: BuiltinSystem::KNIFE_EDGE,
            surface: SurfaceSpec::Implicit {
                phi: "x1^2 + 2*x2^2 + x3^4 - 1".into(),
                sample_box: Some([[-1.5, 1.5], [-1.5, 1.5], [-1.5, 1.5]]),
            },
            disk_radius: None,
            ball_radius: None,
            depth: None,
        });
        for request in &requests {
            let built = build(request).unwrap();
            let n = built.symbolic.state.len();
            let seeds = SampleSeeds::new(sample_key(&built, 5));
            let seeds: Vec<u64> = (0..700).map(|i| seeds.of(i)).collect();
            let (mut chunk, mut drawn) = (Vec::new(), Vec::new());
            built
                .sampler
                .sample_chunk(n, &seeds, &mut chunk, &mut drawn);
            let alone: Vec<Option<Vec<f64>>> =
                seeds.iter().map(|&s| built.sampler.sample(s)).collect();
            assert_eq!(drawn, alone.iter().map(Option::is_some).collect::<Vec<_>>());
            let alone: Vec<f64> = alone.into_iter().flatten().flatten().collect();
            assert_eq!(chunk, alone, "{built:?}");
            assert!(chunk.len() >= 690 * n, "{built:?}: {}", chunk.len() / n);
            let (mut wrong, mut none) = (Vec::new(), Vec::new());
            built
                .sampler
                .sample_chunk(n + 1, &seeds, &mut wrong, &mut none);
            assert!(wrong.is_empty() && none.iter().all(|d| !d), "{built:?}");
        }
    }
}
