//! Helbing & Molnar (1995) social force model: relaxation to a desired velocity, elliptical
//! repulsion from other agents (the robot counts as one), exponential repulsion from walls.
//! The forces themselves are `nav_core_planners::forces` (the social-force robot uses them
//! too); this module holds the crowd's settings and their wall lookup.

use crate::error::{check_range, Result};
use crate::grid::Grid;

/// Social force parameters (defaults from Helbing & Molnar 1995 and pedsim).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SocialForceConfig {
    /// Relaxation time toward the desired velocity [s].
    pub tau: f32,
    /// Agent repulsion strength V0 [m^2/s^2].
    pub v0: f32,
    /// Agent repulsion range sigma [m].
    pub sigma: f32,
    /// Wall repulsion strength U0 [m^2/s^2].
    pub u0: f32,
    /// Wall repulsion range R [m].
    pub r: f32,
    /// Half field of view [deg]; agents outside it are weighted by `out_of_view_weight`.
    pub fov_deg: f32,
    /// Weight of forces from agents outside the field of view [-].
    pub out_of_view_weight: f32,
    /// Time step of the elliptical potential's step length `v_b * dt` [s].
    pub step_time: f32,
    /// Agents and walls farther than this are ignored [m].
    pub cutoff: f32,
    /// Speed cap as a multiple of the desired speed [-].
    pub vmax_factor: f32,
}

impl Default for SocialForceConfig {
    fn default() -> Self {
        Self {
            tau: 0.5,
            v0: 2.1,
            sigma: 0.3,
            u0: 10.0,
            r: 0.2,
            fov_deg: 100.0,
            out_of_view_weight: 0.5,
            step_time: 2.0,
            cutoff: 4.0,
            vmax_factor: 1.3,
        }
    }
}

impl SocialForceConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        check_range("crowd.tau", self.tau, 1e-3, 100.0)?;
        check_range("crowd.v0", self.v0, 0.0, 1e3)?;
        check_range("crowd.sigma", self.sigma, 1e-3, 10.0)?;
        check_range("crowd.u0", self.u0, 0.0, 1e3)?;
        check_range("crowd.r", self.r, 1e-3, 10.0)?;
        check_range("crowd.fov_deg", self.fov_deg, 0.0, 180.0)?;
        check_range(
            "crowd.out_of_view_weight",
            self.out_of_view_weight,
            0.0,
            1.0,
        )?;
        check_range("crowd.step_time", self.step_time, 0.0, 10.0)?;
        check_range("crowd.cutoff", self.cutoff, 0.0, 100.0)?;
        check_range("crowd.vmax_factor", self.vmax_factor, 1.0, 10.0)
    }
}

/// One agent as the force model sees it.
pub use nav_core_planners::forces::Agent;

use nav_core_planners::forces;

/// Repulsive force on agent `a` [m/s^2] from agent `b` through the elliptical potential
/// V(b) = V0 exp(-b / sigma), 2b = sqrt((|r| + |r - y|)^2 - |y|^2), y = v_b * step_time
/// ([`forces::agent_repulsion`], shared with the social-force robot).
#[inline]
pub fn agent_repulsion(cfg: &SocialForceConfig, a: &Agent, b: &Agent) -> [f32; 2] {
    forces::agent_repulsion(cfg.v0, cfg.sigma, cfg.step_time, a, b)
}

/// Field-of-view weight: 1 if `other` lies within the half-angle of `e` (desired direction)
/// as seen from `pos`, else `out_of_view_weight`.
#[inline]
pub fn view_weight(cfg: &SocialForceConfig, e: [f32; 2], pos: [f32; 2], other: [f32; 2]) -> f32 {
    forces::view_weight(cfg.fov_deg, cfg.out_of_view_weight, e, pos, other)
}

/// Wall repulsion [m/s^2]: U0/R exp(-d/R) along the direction away from the nearest wall point.
#[inline]
pub fn wall_repulsion(cfg: &SocialForceConfig, grid: &Grid, pos: [f32; 2]) -> [f32; 2] {
    forces::obstacle_repulsion(
        cfg.u0,
        cfg.r,
        cfg.cutoff,
        pos,
        grid.nearest_obstacle_fast(pos),
    )
}

/// New velocity after `dt`: exact exponential relaxation toward `desired` (time constant tau)
/// plus the other forces integrated explicitly, capped at `vmax`.
#[inline]
pub fn integrate_velocity(
    cfg: &SocialForceConfig,
    vel: [f32; 2],
    desired: [f32; 2],
    other_force: [f32; 2],
    dt: f32,
    vmax: f32,
) -> [f32; 2] {
    forces::integrate_velocity(cfg.tau, vel, desired, other_force, dt, vmax)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repulsion_points_away_and_decays() {
        let cfg = SocialForceConfig::default();
        let a = Agent {
            pos: [0.0, 0.0],
            vel: [0.0, 0.0],
        };
        let near = Agent {
            pos: [0.5, 0.0],
            vel: [0.0, 0.0],
        };
        let far = Agent {
            pos: [1.5, 0.0],
            vel: [0.0, 0.0],
        };
        let f_near = agent_repulsion(&cfg, &a, &near);
        let f_far = agent_repulsion(&cfg, &a, &far);
        assert!(f_near[0] < 0.0 && f_near[1].abs() < 1e-6);
        assert!(f_far[0].abs() < f_near[0].abs());
        // Static agents: b = |r| and the force magnitude is V0/sigma exp(-|r|/sigma).
        let expected = cfg.v0 / cfg.sigma * (-0.5f32 / cfg.sigma).exp();
        assert!((f_near[0].abs() - expected).abs() < 1e-4);
    }

    #[test]
    fn relaxation_is_exponential() {
        let cfg = SocialForceConfig::default();
        let mut v = [0.0, 0.0];
        let dt = 0.05;
        for _ in 0..10 {
            v = integrate_velocity(&cfg, v, [1.0, 0.0], [0.0, 0.0], dt, 10.0);
        }
        // After t = tau, v = 1 - e^-1.
        assert!((v[0] - (1.0 - (-1.0f32).exp())).abs() < 1e-5);
    }
}
