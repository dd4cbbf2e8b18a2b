//! Derived settings follow their source unless given explicitly; the defaults stay as they were.
use nav_core_engine::{TaskConfig, WorldConfig};

fn world(pairs: &[(&str, f64)]) -> WorldConfig {
    let pairs: Vec<(String, f64)> = pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    WorldConfig::default().with_overrides(&pairs).unwrap()
}

#[test]
fn the_inscribed_radius_follows_the_robot_radius_unless_given() {
    let default = world(&[]);
    assert_eq!(default.costmap.inscribed_radius, default.robot.radius);
    assert_eq!(default.costmap.inscribed_radius, 0.25);
    let bigger = world(&[("robot.radius", 0.4)]);
    assert_eq!(bigger.costmap.inscribed_radius, 0.4);
    // Given explicitly, it wins (in either order of the overrides).
    for pairs in [
        [("robot.radius", 0.4), ("costmap.inscribed_radius", 0.3)],
        [("costmap.inscribed_radius", 0.3), ("robot.radius", 0.4)],
    ] {
        let c = world(&pairs);
        assert_eq!((c.robot.radius, c.costmap.inscribed_radius), (0.4, 0.3));
    }
    // The default value given explicitly stays put when the radius changes.
    let c = world(&[("costmap.inscribed_radius", 0.25), ("robot.radius", 0.4)]);
    assert_eq!(c.costmap.inscribed_radius, 0.25);
}

#[test]
fn task_defaults_follow_the_robot_and_the_control_period() {
    let w = world(&[
        ("robot.v_max", 1.0),
        ("robot.w_max", 0.8),
        ("robot.acc_v", 2.0),
        ("robot.acc_w", 3.0),
        ("timing.control_period", 0.2),
    ]);
    let t = TaskConfig::for_world(&w);
    assert_eq!(
        (
            t.planner.dwa.v_max,
            t.planner.dwa.w_max,
            t.planner.dwa.acc_v,
            t.planner.dwa.acc_w
        ),
        (1.0, 0.8, 2.0, 3.0)
    );
    assert_eq!(t.planner.dwa.control_period, 0.2);
    assert_eq!(t.safety.pursuit.w_max, 0.8);
    assert_eq!(
        t.planner.dwa.v_min, 0.0,
        "DWA does not plan reversing, whatever robot.v_min"
    );
    // An explicit task setting wins over the derived one.
    let mut t = TaskConfig::for_world(&w);
    t.set("dwa.v_max", 0.7).unwrap();
    assert_eq!(t.planner.dwa.v_max, 0.7);
}

#[test]
fn the_defaults_are_what_they_were() {
    // Deriving must not move a default: results with default settings reproduce exactly.
    let t = TaskConfig::default();
    let d = nav_core_planners::DwaConfig::default();
    assert_eq!(t.planner.dwa, d);
    assert_eq!(t.safety, nav_core_planners::SafetyConfig::default());
    assert_eq!(TaskConfig::for_world(&WorldConfig::default()), t);
    let w = world(&[]);
    assert_eq!(w.costmap, nav_core_engine::CostmapConfig::default());
}
