//! The headway rule (`crowd.headway.*`, off by default): a walker's desired speed is capped by
//! the free gap to the person it follows, (gap - min_gap) / time. People need more room the
//! faster they walk (step length grows with speed: Weidmann 1993; Seyfried, Steffen, Klingsch
//! & Boltes 2005, *The fundamental diagram of pedestrian movement revisited*, J. Stat. Mech.
//! P10002, who fit the space a person needs in single file as 0.36 m + 1.06 s times its
//! speed). None of the crowd models has that on its own, so their corridor speed does not
//! fall with density (docs/crowd.md, "Speed–density"); this rule gives them the decline.
//! Applied to the desired velocity of every walking person, before the crowd model responds,
//! so it works alike under `social_force`, `ttc` and `orca`.

use super::World;
use crate::error::{check_range, Result};

/// The headway rule's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadwayConfig {
    /// Time headway [s]: the free gap a walker keeps to the person ahead per m/s of its speed
    /// (0: the rule is off).
    pub time: f32,
    /// Free gap [m] (footprint to footprint) at which a walker stands.
    pub min_gap: f32,
}

impl Default for HeadwayConfig {
    fn default() -> Self {
        Self {
            time: 0.0,
            min_gap: 0.0,
        }
    }
}

impl HeadwayConfig {
    /// Checks the ranges `config_fields!` declares.
    pub fn validate(&self) -> Result<()> {
        check_range("crowd.headway.time", self.time, 0.0, 10.0)?;
        check_range("crowd.headway.min_gap", self.min_gap, 0.0, 5.0)
    }
}

impl World {
    /// `desired` (person `i`'s desired velocity at `positions[i]`) capped by the headway rule,
    /// and, where the rule binds, the walking direction and the cap: the highest speed
    /// [`forward_capped`] lets the person's velocity have along it, so that the push of people
    /// behind does not walk it into the gap either (its sidestep stays free).
    pub(super) fn headway_limit(
        &self,
        i: usize,
        positions: &[[f32; 2]],
        velocities: &[[f32; 2]],
        desired: [f32; 2],
    ) -> ([f32; 2], Option<([f32; 2], f32)>) {
        let h = self.cfg.crowd.headway;
        let speed = desired[0].hypot(desired[1]);
        if h.time <= 0.0 || speed < 1e-6 {
            return (desired, None);
        }
        let u = [desired[0] / speed, desired[1] / speed];
        let me = positions[i];
        let ri = self.peds[i].radius;
        // A gap beyond this caps nothing.
        let reach = h.min_gap + h.time * speed;
        let group = self.peds[i].group();
        let social = self.social.active();
        let mut gap = f32::INFINITY;
        for (j, (p, v)) in positions.iter().zip(velocities).enumerate() {
            let d = [p[0] - me[0], p[1] - me[1]];
            let along = d[0] * u[0] + d[1] * u[1];
            let rsum = ri + self.peds[j].radius;
            if j == i || along <= 0.0 || along > reach + rsum {
                continue;
            }
            let across = (d[0] * u[1] - d[1] * u[0]).abs();
            if across >= rsum || v[0] * u[0] + v[1] * u[1] <= 0.0 {
                continue;
            }
            if (group != 0 && self.peds[j].group() == group)
                || (social && self.social_pair_exempt(i, j))
            {
                continue;
            }
            gap = gap.min(along - (rsum * rsum - across * across).sqrt());
        }
        if gap >= reach {
            return (desired, None);
        }
        let cap = (gap - h.min_gap).max(0.0) / h.time;
        (
            [desired[0] * cap / speed, desired[1] * cap / speed],
            Some((u, cap)),
        )
    }
}

/// `v` with its component along the unit vector `u` at most `cap` (the headway rule's
/// forward cap; the component across `u` unchanged).
pub(super) fn forward_capped(v: [f32; 2], limit: Option<([f32; 2], f32)>) -> [f32; 2] {
    match limit {
        Some((u, cap)) => {
            let along = v[0] * u[0] + v[1] * u[1];
            if along > cap {
                [v[0] - (along - cap) * u[0], v[1] - (along - cap) * u[1]]
            } else {
                v
            }
        }
        None => v,
    }
}
