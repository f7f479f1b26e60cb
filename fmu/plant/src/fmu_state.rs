//! The NaoPlant model's part of an FMU state (the glue adds its own around it): the walk
//! clock and the plant's snapshot.

use frame::Format;
use serde::{Deserialize, Serialize};

use crate::clock::WalkClock;

const FORMAT: Format = Format {
    name: "NaoPlant FMU state",
    magic: *b"NDRLPFMU",
    version: 1,
};

/// What [`fmi2::Model::save`] writes.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct PlantState {
    /// Where the walk period stands and the latched command.
    pub clock: WalkClock,
    /// [`nao_plant::Plant::snapshot`].
    pub plant: Vec<u8>,
}

impl PlantState {
    pub(crate) fn encode(&self) -> Vec<u8> {
        FORMAT.encode(self)
    }

    pub(crate) fn decode(bytes: &[u8]) -> Result<PlantState, String> {
        FORMAT.decode(bytes).map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_state_round_trips_and_a_short_one_is_refused_by_name() {
        let mut clock = WalkClock::default();
        clock.advance(0.2, 0.12, [1.0, -2.0, 3.5], |_| false);
        let state = PlantState {
            clock,
            plant: vec![7; 5],
        };
        let bytes = state.encode();
        assert_eq!(PlantState::decode(&bytes).unwrap(), state);
        let e = PlantState::decode(&bytes[..30]).unwrap_err();
        assert!(e.starts_with("NaoPlant FMU state truncated"), "{e}");
    }
}
