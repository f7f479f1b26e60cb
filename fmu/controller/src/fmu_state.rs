//! The DrlController model's part of an FMU state (the glue adds its own around it): the
//! learner snapshot, itself a framed file of drl, and the episode's telemetry tally.

use frame::Format;
use serde::{Deserialize, Serialize};

use crate::telemetry::Tally;

const FORMAT: Format = Format {
    name: "DrlController FMU state",
    magic: *b"NDRLCFMU",
    version: 1,
};

/// What [`fmi2::Model::save`] writes.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct ControllerState {
    /// [`drl::Controller::snapshot`].
    pub snapshot: Vec<u8>,
    /// The current episode's tally.
    pub tally: Tally,
}

impl ControllerState {
    pub(crate) fn encode(&self) -> Vec<u8> {
        FORMAT.encode(self)
    }

    pub(crate) fn decode(bytes: &[u8]) -> Result<ControllerState, String> {
        FORMAT.decode(bytes).map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_state_round_trips_and_a_flipped_byte_is_refused_by_name() {
        let state = ControllerState {
            snapshot: vec![1, 2, 3, 250],
            tally: Tally {
                steps: 41,
                ret: -12.75,
            },
        };
        let mut bytes = state.encode();
        assert_eq!(ControllerState::decode(&bytes).unwrap(), state);
        // The glue's frame guards the whole FMU state; this one names the model's part.
        bytes[20] ^= 1;
        let e = ControllerState::decode(&bytes).unwrap_err();
        assert!(e.starts_with("DrlController FMU state is corrupt"), "{e}");
    }
}
