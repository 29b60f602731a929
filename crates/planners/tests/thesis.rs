//! The shared worked examples (`chaplygin_planners::thesis`) plan and, integrated, reach
//! their goals; the inputs the xtask figures and the benches use are the ones tested here.

#![allow(clippy::unwrap_used)] // in tests a failed unwrap is a failed test

use chaplygin_planners::{plan_knife_edge, plan_rolling_disk, plan_rolling_sphere, thesis};

/// The bound for the worked examples: position, heading, attitude and rest.
const GOAL_TOL: f64 = 1e-9;

#[test]
fn every_worked_example_reaches_its_goal() {
    for e in thesis::knife_edge().unwrap() {
        let plan = plan_knife_edge(&e.surface, &e.start, &e.goal, &e.timing, &e.options).unwrap();
        let error = plan.verification.unwrap().error;
        assert!(error.max() < GOAL_TOL, "{}: {error:?}", e.number);
    }
    for e in thesis::rolling_disk().unwrap() {
        let r = e.radius.unwrap();
        let plan =
            plan_rolling_disk(&e.surface, r, &e.start, &e.goal, &e.timing, &e.options).unwrap();
        let error = plan.verification.unwrap().error;
        assert!(error.max() < GOAL_TOL, "{}: {error:?}", e.number);
    }
    for e in thesis::rolling_sphere().unwrap() {
        let r = e.radius.unwrap();
        let plan =
            plan_rolling_sphere(&e.surface, r, &e.start, &e.goal, &e.timing, &e.options).unwrap();
        let error = plan.verification.unwrap().error;
        assert!(error.max() < GOAL_TOL, "{}: {error:?}", e.number);
    }
}
