//! One surface schema: the same JSON `"surface"` objects give the same `AnySurface`
//! through the audit's built-in system request (`audit::BuiltinSystemRequest`, which
//! keeps geometry's `SurfaceSpec`) and through `surface::from_json` that simulate and plan
//! use; a missing field is the one default of `chaplygin_geometry::spec::defaults` on
//! both; the errors are the same, with the audit's source in front; the labels.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use chaplygin_api::audit::{BuiltinSystemRequest, System};
use chaplygin_api::surface::from_json;
use chaplygin_geometry::spec::defaults;
use chaplygin_geometry::{
    AnySurface, Cylinder, Ellipsoid, FormulaSurface, Hyperboloid, Plane, Sphere, SurfaceSpec, Torus,
};
use nalgebra::Vector3;
use serde_json::{Value, json};

/// The surface through the built-in system request.
fn via_lie(surface: &Value) -> (SurfaceSpec, AnySurface) {
    let request = BuiltinSystemRequest::from_value(
        json!({"system": "knife_edge", "surface": surface}),
        "spec",
    )
    .unwrap_or_else(|e| panic!("the audit refuses {surface}: {e}"));
    let built = request
        .surface
        .build()
        .unwrap_or_else(|e| panic!("lie cannot build {surface}: {e}"));
    (request.surface, built)
}

fn via_api(surface: &Value) -> AnySurface {
    from_json(surface.clone(), "surface").unwrap_or_else(|e| panic!("api refuses {surface}: {e}"))
}

fn v(a: [f64; 3]) -> Vector3<f64> {
    Vector3::from(a)
}

#[test]
fn the_same_json_gives_the_same_surface_on_both_paths() {
    let e3 = v(defaults::plane_normal());
    let phi = "x1^2/4 + x2^2 + x3^2 - 1";
    let cases: Vec<(Value, AnySurface)> = vec![
        (json!({"type": "plane"}), Plane::horizontal().into()),
        (
            json!({"type": "plane", "point": [0, 0, 1]}),
            Plane::new(v([0.0, 0.0, 1.0]), e3).unwrap().into(),
        ),
        (
            json!({"type": "plane", "normal": [1, 0, 1]}),
            Plane::new(Vector3::zeros(), v([1.0, 0.0, 1.0]))
                .unwrap()
                .into(),
        ),
        (
            json!({"type": "plane", "point": [1, 2, 3], "normal": [0, 2, 0]}),
            Plane::new(v([1.0, 2.0, 3.0]), v([0.0, 2.0, 0.0]))
                .unwrap()
                .into(),
        ),
        (
            json!({"type": "sphere"}),
            Sphere::centered(1.0).unwrap().into(),
        ),
        (
            json!({"type": "sphere", "radius": 2.5}),
            Sphere::centered(2.5).unwrap().into(),
        ),
        (
            json!({"type": "sphere", "center": [1, 0, -1]}),
            Sphere::new(v([1.0, 0.0, -1.0]), 1.0).unwrap().into(),
        ),
        (
            json!({"type": "sphere", "radius": 3, "center": [0, 1, 0]}),
            Sphere::new(v([0.0, 1.0, 0.0]), 3.0).unwrap().into(),
        ),
        (
            json!({"type": "hyperboloid"}),
            Hyperboloid::new(1.0).unwrap().into(),
        ),
        (
            json!({"type": "hyperboloid", "waist": 0.5}),
            Hyperboloid::new(0.5).unwrap().into(),
        ),
        (
            json!({"type": "torus"}),
            Torus::new(2.0, 1.0).unwrap().into(),
        ),
        (
            json!({"type": "torus", "major_radius": 5}),
            Torus::new(5.0, 1.0).unwrap().into(),
        ),
        (
            json!({"type": "torus", "minor_radius": 0.5}),
            Torus::new(2.0, 0.5).unwrap().into(),
        ),
        (
            json!({"type": "torus", "major_radius": 5, "minor_radius": 2}),
            Torus::new(5.0, 2.0).unwrap().into(),
        ),
        (
            json!({"type": "ellipsoid"}),
            Ellipsoid::new([2.0, 1.0, 0.5]).unwrap().into(),
        ),
        (
            json!({"type": "ellipsoid", "semi_axes": [1, 2, 3]}),
            Ellipsoid::new([1.0, 2.0, 3.0]).unwrap().into(),
        ),
        (
            json!({"type": "cylinder"}),
            Cylinder::new(1.0).unwrap().into(),
        ),
        (
            json!({"type": "cylinder", "radius": 0.25}),
            Cylinder::new(0.25).unwrap().into(),
        ),
        (
            json!({"type": "implicit", "phi": phi}),
            FormulaSurface::new(phi).unwrap().into(),
        ),
        (
            json!({"type": "implicit", "phi": phi, "sample_box": [[-2, 2], [-1, 1], [-1, 1]]}),
            FormulaSurface::new(phi).unwrap().into(),
        ),
    ];
    for (surface, expected) in &cases {
        let (_, lie) = via_lie(surface);
        assert_eq!(&lie, expected, "lie path of {surface}");
        assert_eq!(&via_api(surface), expected, "api path of {surface}");
    }
}

#[test]
fn the_defaults_are_one_table() {
    assert_eq!(defaults::plane_point(), [0.0; 3]);
    assert_eq!(defaults::plane_normal(), [0.0, 0.0, 1.0]);
    assert_eq!(defaults::sphere_radius(), 1.0);
    assert_eq!(defaults::sphere_center(), [0.0; 3]);
    assert_eq!(defaults::hyperboloid_waist(), 1.0);
    assert_eq!(defaults::torus_major_radius(), 2.0);
    assert_eq!(defaults::torus_minor_radius(), 1.0);
    assert_eq!(defaults::ellipsoid_semi_axes(), [2.0, 1.0, 0.5]);
    assert_eq!(defaults::cylinder_radius(), 1.0);
    // serde fills a missing field from the table.
    let spec = |s: Value| via_lie(&s).0;
    assert_eq!(spec(json!({"type": "plane"})), SurfaceSpec::plane());
    assert_eq!(spec(json!({"type": "sphere"})), SurfaceSpec::sphere(1.0));
    assert_eq!(
        spec(json!({"type": "torus"})),
        SurfaceSpec::Torus {
            major_radius: 2.0,
            minor_radius: 1.0
        }
    );
    assert_eq!(
        spec(json!({"type": "implicit", "phi": "x3"})),
        SurfaceSpec::Implicit {
            phi: "x3".into(),
            sample_box: None
        }
    );
}

#[test]
fn labels_keep_the_audit_names_and_add_only_non_defaults() {
    let label = |s: Value| via_lie(&s).0.label();
    assert_eq!(label(json!({"type": "plane"})), "plane");
    assert_eq!(label(json!({"type": "sphere"})), "sphere(R=1)");
    assert_eq!(label(json!({"type": "sphere", "radius": 2})), "sphere(R=2)");
    assert_eq!(label(json!({"type": "hyperboloid"})), "hyperboloid(a=1)");
    assert_eq!(label(json!({"type": "torus"})), "torus(R=2, r=1)");
    assert_eq!(label(json!({"type": "ellipsoid"})), "ellipsoid(2, 1, 0.5)");
    assert_eq!(
        label(json!({"type": "cylinder", "radius": 0.5})),
        "cylinder(r=0.5)"
    );
    assert_eq!(
        label(
            json!({"type": "implicit", "phi": "x3 - x1^2", "sample_box": [[-1, 1], [-1, 1], [-1, 1]]})
        ),
        "implicit(x3 - x1^2)"
    );
    assert_eq!(
        label(json!({"type": "plane", "point": [0, 0, 1]})),
        "plane(point=[0, 0, 1])"
    );
    assert_eq!(
        label(json!({"type": "plane", "point": [0, 0, 0], "normal": [1, 0, 0]})),
        "plane(normal=[1, 0, 0])"
    );
    assert_eq!(
        label(json!({"type": "sphere", "center": [1, 0, 0.5]})),
        "sphere(R=1, center=[1, 0, 0.5])"
    );
}

#[test]
fn the_sampler_needs_a_box_for_an_implicit_surface_and_builds_on_a_moved_sphere() {
    let request = |surface: Value| {
        System::from_value(
            json!({"system": "knife_edge", "surface": surface}),
            "spec",
            None,
        )
    };
    let err = request(json!({"type": "implicit", "phi": "x3 - x1^2"})).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("spec: surface.sample_box: missing"),
        "{err}"
    );
    // A moved sphere and a tilted plane, refused by brackets before, now build and sample.
    for surface in [
        json!({"type": "sphere", "radius": 2, "center": [1, 2, 3]}),
        json!({"type": "plane", "point": [0, 0, 1], "normal": [1, 1, 1]}),
    ] {
        let built = request(surface.clone()).expect("builds").loaded.built;
        assert!(built.sampler.sample(7).is_some(), "samples on {surface}");
    }
}

#[test]
fn a_null_radius_is_still_refused_on_both_paths() {
    for (surface, name) in [
        (json!({"type": "sphere", "radius": null}), "surface.radius"),
        (
            json!({"type": "torus", "minor_radius": null}),
            "surface.minor_radius",
        ),
        (
            json!({"type": "ellipsoid", "semi_axes": null}),
            "surface.semi_axes",
        ),
        (
            json!({"type": "cylinder", "radius": null}),
            "surface.radius",
        ),
    ] {
        let err = from_json(surface.clone(), "surface")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(name) && err.contains("null"),
            "{surface}: {err}"
        );
        let audit = BuiltinSystemRequest::from_value(
            json!({"system": "knife_edge", "surface": surface}),
            "systems[0]",
        )
        .unwrap_err()
        .to_string();
        assert_eq!(audit, format!("systems[0]: {err}"), "{surface}");
    }
}

/// A report's surface (geometry's `Serialize`) reads back, through the one reader, as the
/// same spec.
#[test]
fn a_serialised_spec_reads_back_as_itself() {
    for spec in [
        SurfaceSpec::plane(),
        SurfaceSpec::Plane {
            point: [1.0, 2.0, 3.0],
            normal: [0.0, 1.0, 1.0],
        },
        SurfaceSpec::Sphere {
            radius: 2.5,
            center: [1.0, 0.0, -1.0],
        },
        SurfaceSpec::Hyperboloid { waist: 0.5 },
        SurfaceSpec::Torus {
            major_radius: 3.0,
            minor_radius: 0.5,
        },
        SurfaceSpec::Ellipsoid {
            semi_axes: [1.0, 2.0, 3.0],
        },
        SurfaceSpec::Cylinder { radius: 0.25 },
        SurfaceSpec::Implicit {
            phi: "x3 - x1^2".into(),
            sample_box: Some([[-1.0, 1.0], [-2.0, 2.0], [-0.5, 0.5]]),
        },
    ] {
        let value = serde_json::to_value(&spec).unwrap();
        let (back, _) = chaplygin_api::surface::spec_from_json(value, "surface").unwrap();
        assert_eq!(back, spec);
    }
}
