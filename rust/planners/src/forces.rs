//! The social force model's forces (Helbing & Molnar 1995), one implementation for the
//! engine's crowd (its `social_force` module passes `crowd.*` settings in) and for the
//! social-force robot ([`crate::SocialForcePlanner`], the robot as one more pedestrian).
//! Plain functions of the parameters they read, so each caller keeps its own settings.

/// One agent as the force model sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agent {
    /// Position \[m\].
    pub pos: [f32; 2],
    /// Velocity \[m/s\].
    pub vel: [f32; 2],
}

/// Repulsive force on agent `a` \[m/s²\] from agent `b` through the elliptical potential
/// V(b) = V0 exp(-b / sigma), 2b = sqrt((|r| + |r - y|)² - |y|²), y = v_b * step_time
/// (`v0` \[m²/s²\], `sigma` \[m\], `step_time` \[s\]).
#[inline]
pub fn agent_repulsion(v0: f32, sigma: f32, step_time: f32, a: &Agent, b: &Agent) -> [f32; 2] {
    let r = [a.pos[0] - b.pos[0], a.pos[1] - b.pos[1]];
    let y = [b.vel[0] * step_time, b.vel[1] * step_time];
    let ry = [r[0] - y[0], r[1] - y[1]];
    let na = (r[0] * r[0] + r[1] * r[1]).sqrt().max(1e-6);
    let nb = (ry[0] * ry[0] + ry[1] * ry[1]).sqrt().max(1e-6);
    let ny2 = y[0] * y[0] + y[1] * y[1];
    let bb = (((na + nb) * (na + nb) - ny2).max(1e-12)).sqrt() * 0.5;
    // grad_r b = (A + B) (r/A + (r - y)/B) / (4 b)
    let k = (na + nb) / (4.0 * bb.max(1e-6));
    let grad = [k * (r[0] / na + ry[0] / nb), k * (r[1] / na + ry[1] / nb)];
    let mag = v0 / sigma * (-bb / sigma).exp();
    [mag * grad[0], mag * grad[1]]
}

/// Field-of-view weight: 1 if `other` lies within `fov_deg` (half-angle) of `e` (desired
/// direction) as seen from `pos`, else `out_of_view_weight`.
#[inline]
pub fn view_weight(
    fov_deg: f32,
    out_of_view_weight: f32,
    e: [f32; 2],
    pos: [f32; 2],
    other: [f32; 2],
) -> f32 {
    let d = [other[0] - pos[0], other[1] - pos[1]];
    let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
    if n < 1e-6 {
        return 1.0;
    }
    let cos = (e[0] * d[0] + e[1] * d[1]) / n;
    if cos >= fov_deg.to_radians().cos() {
        1.0
    } else {
        out_of_view_weight
    }
}

/// Obstacle repulsion \[m/s²\] at `pos` from its nearest obstacle point `(d, q)` (distance
/// \[m\] and point): U0/R exp(-d/R) away from `q`, none beyond `cutoff` \[m\] or without one.
#[inline]
pub fn obstacle_repulsion(
    u0: f32,
    r: f32,
    cutoff: f32,
    pos: [f32; 2],
    nearest: Option<(f32, [f32; 2])>,
) -> [f32; 2] {
    let Some((d, q)) = nearest else {
        return [0.0, 0.0];
    };
    if d > cutoff || d < 1e-6 {
        return [0.0, 0.0];
    }
    let mag = u0 / r * (-d / r).exp();
    [mag * (pos[0] - q[0]) / d, mag * (pos[1] - q[1]) / d]
}

/// New velocity after `dt` \[s\]: exact exponential relaxation toward `desired` (time constant
/// `tau` \[s\]) plus the other forces integrated explicitly, capped at `vmax` \[m/s\].
#[inline]
pub fn integrate_velocity(
    tau: f32,
    vel: [f32; 2],
    desired: [f32; 2],
    other_force: [f32; 2],
    dt: f32,
    vmax: f32,
) -> [f32; 2] {
    let decay = (-dt / tau).exp();
    let mut v = [
        desired[0] + (vel[0] - desired[0]) * decay + other_force[0] * dt,
        desired[1] + (vel[1] - desired[1]) * decay + other_force[1] * dt,
    ];
    let s = (v[0] * v[0] + v[1] * v[1]).sqrt();
    if s > vmax {
        v = [v[0] * vmax / s, v[1] * vmax / s];
    }
    v
}
