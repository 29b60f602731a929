#![allow(clippy::print_stdout)]
use chaplygin_geometry::{Surface, Torus};
use chaplygin_integrator::ode::{AdaptiveOptions, AdaptiveScheme, AdaptiveSolver};
use chaplygin_integrator::{IntegratorConfig, Method, Segment, simulate};
use chaplygin_systems::{ControlAffine, KnifeEdge, KnifeEdgeState};
use nalgebra::{SVector, Vector2, Vector3};
fn main() {
    let torus = Torus::new(5.0, 2.0).unwrap();
    let x = Vector3::new(7.0, 0.0, 0.0);
    let n = torus.normal(&x);
    let v = Vector3::new(0.0, 1.0, 1.0);
    let heading = (v - n * n.dot(&v)).normalize();
    let knife = KnifeEdge::new(torus);
    let q0 = KnifeEdgeState { x, heading }.to_vector();
    let u = Vector2::new(1.0, 0.3);
    for t_end in [10.0, 30.0] {
    let fixed = |scheme, h: f64| {
        let f = |_t: f64, y: &SVector<f64, 6>| knife.velocity(y, &u);
        let o = AdaptiveOptions::new(scheme, 1e-3, 1e-3);
        let mut s = AdaptiveSolver::new(scheme, f, 0.0, q0, o).unwrap();
        for _ in 0..(t_end / h).round() as usize { s.step_fixed(h).unwrap(); }
        *s.y()
    };
    let best = fixed(AdaptiveScheme::Dop853, 0.004);
    let best2 = fixed(AdaptiveScheme::Dop853, 0.002);
    let config = IntegratorConfig { method: Method::Dop853, rtol: 1e-13, atol: 1e-13, project: false, ..IntegratorConfig::default() };
    let r = simulate(&knife, &q0, &[Segment::new(t_end, u)], &config, None).unwrap().final_state;
    println!("T {t_end} ref err {:e} best-best2 {:e}", (r - best).amax(), (best-best2).amax());
    for h in [0.2, 0.1, 0.05, 0.025, 0.0125, 0.00625] {
        let y = fixed(AdaptiveScheme::Dopri5, h);
        println!("h {h} err {:e} vs ref {:e}", (y - best).amax(), (y-r).amax());
    }
    }
}
