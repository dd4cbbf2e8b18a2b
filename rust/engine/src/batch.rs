//! Many worlds stepped in one call, in parallel over worlds (rayon).

use rayon::prelude::*;

use crate::error::{config_error, Result};
use crate::world::World;

/// A batch of independent worlds.
pub struct BatchWorld {
    /// The worlds, in order.
    pub worlds: Vec<World>,
}

impl BatchWorld {
    /// Wraps existing worlds.
    pub fn new(worlds: Vec<World>) -> Self {
        Self { worlds }
    }

    /// Number of worlds.
    pub fn len(&self) -> usize {
        self.worlds.len()
    }

    /// `true` when there are no worlds.
    pub fn is_empty(&self) -> bool {
        self.worlds.is_empty()
    }

    /// Steps world `i` with `actions[i] = (v, w)`, all worlds in parallel.
    pub fn step(&mut self, actions: &[[f32; 2]]) -> Result<()> {
        if actions.len() != self.worlds.len() {
            return Err(config_error(
                "actions",
                format!(
                    "got {} actions for {} worlds; expected one (v, w) per world",
                    actions.len(),
                    self.worlds.len()
                ),
            ));
        }
        self.worlds
            .par_iter_mut()
            .zip(actions.par_iter())
            .map(|(w, a)| w.step(a[0], a[1]))
            .collect::<Result<Vec<()>>>()?;
        Ok(())
    }
}
