//! The closed-form flows through `AnySurface` are exactly the inner surface's: bit for
//! bit on the plane and the sphere, none on every other surface.

use chaplygin_geometry::{AnySurface, Plane, Sphere, Torus};
use chaplygin_systems::{
    ExactFlow, KnifeEdge, KnifeEdgeState, RollingDisk, RollingDiskState, RollingSphere,
    RollingSphereState,
};
use nalgebra::{Matrix3, Vector2, Vector3};

fn surfaces() -> Result<(Plane, Sphere, Torus), Box<dyn std::error::Error>> {
    Ok((
        Plane::new(Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.0, 0.0, 2.0))?,
        Sphere::new(Vector3::new(1.0, -1.0, 0.5), 2.0)?,
        Torus::new(5.0, 2.0)?,
    ))
}

#[test]
fn knife_edge() -> Result<(), Box<dyn std::error::Error>> {
    let (plane, sphere, torus) = surfaces()?;
    let u = Vector2::new(0.7, -0.3);
    let on_plane = KnifeEdgeState {
        x: Vector3::new(1.0, 2.0, 1.0),
        heading: Vector3::x(),
    }
    .to_vector();
    let on_sphere = KnifeEdgeState {
        x: Vector3::new(3.0, -1.0, 0.5),
        heading: Vector3::z(),
    }
    .to_vector();
    assert_eq!(
        KnifeEdge::new(AnySurface::from(plane.clone())).exact_flow(&on_plane, &u, 1.3),
        KnifeEdge::new(plane).exact_flow(&on_plane, &u, 1.3)
    );
    assert_eq!(
        KnifeEdge::new(AnySurface::from(sphere.clone())).exact_flow(&on_sphere, &u, 1.3),
        KnifeEdge::new(sphere).exact_flow(&on_sphere, &u, 1.3)
    );
    assert!(
        KnifeEdge::new(AnySurface::from(torus))
            .exact_flow(&on_plane, &u, 1.0)
            .is_none()
    );
    Ok(())
}

#[test]
fn rolling_disk() -> Result<(), Box<dyn std::error::Error>> {
    let (plane, sphere, torus) = surfaces()?;
    let u = Vector2::new(0.2, 0.1);
    let start = |x: Vector3<f64>, heading: Vector3<f64>| {
        RollingDiskState {
            x,
            heading,
            roll_rate: 0.5,
            steer_rate: -0.2,
        }
        .to_vector()
    };
    let on_plane = start(Vector3::new(1.0, 2.0, 1.0), Vector3::y());
    let on_sphere = start(Vector3::new(3.0, -1.0, 0.5), Vector3::z());
    assert_eq!(
        RollingDisk::new(AnySurface::from(plane.clone()), 0.3)?.exact_flow(&on_plane, &u, 2.0),
        RollingDisk::new(plane, 0.3)?.exact_flow(&on_plane, &u, 2.0)
    );
    assert_eq!(
        RollingDisk::new(AnySurface::from(sphere.clone()), 0.3)?.exact_flow(&on_sphere, &u, 2.0),
        RollingDisk::new(sphere, 0.3)?.exact_flow(&on_sphere, &u, 2.0)
    );
    assert!(
        RollingDisk::new(AnySurface::from(torus), 0.3)?
            .exact_flow(&on_plane, &u, 2.0)
            .is_none()
    );
    Ok(())
}

#[test]
fn rolling_sphere() -> Result<(), Box<dyn std::error::Error>> {
    let (plane, sphere, torus) = surfaces()?;
    let u = Vector2::new(0.4, -0.9);
    let start = |x: Vector3<f64>, gamma: Vector3<f64>, sigma: Vector3<f64>| {
        RollingSphereState {
            x,
            attitude: Matrix3::identity(),
            gamma,
            sigma,
        }
        .to_vector()
    };
    let on_plane = start(Vector3::new(1.0, 2.0, 1.0), Vector3::x(), Vector3::y());
    let on_sphere = start(Vector3::new(3.0, -1.0, 0.5), Vector3::y(), Vector3::z());
    assert_eq!(
        RollingSphere::new(AnySurface::from(plane.clone()), 0.5)?.exact_flow(&on_plane, &u, 0.8),
        RollingSphere::new(plane, 0.5)?.exact_flow(&on_plane, &u, 0.8)
    );
    assert_eq!(
        RollingSphere::new(AnySurface::from(sphere.clone()), 0.5)?.exact_flow(&on_sphere, &u, 0.8),
        RollingSphere::new(sphere, 0.5)?.exact_flow(&on_sphere, &u, 0.8)
    );
    assert!(
        RollingSphere::new(AnySurface::from(torus), 0.5)?
            .exact_flow(&on_plane, &u, 0.8)
            .is_none()
    );
    Ok(())
}
