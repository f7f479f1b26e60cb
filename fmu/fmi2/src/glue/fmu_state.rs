//! FMU states: `fmi2GetFMUstate` / `fmi2SetFMUstate` and their serialized form, the glue's
//! part (phase, time, values, the model's bytes) as a serde value in the one `frame`.

use frame::Format;
use serde::{Deserialize, Serialize};

use super::Component;
use crate::ffi::Status;
use crate::model::Model;
use crate::state::{Call, Phase};
use crate::values::{StoredValues, Values};

/// The serialized FMU state of any model behind this glue.
const FMU_STATE: Format = Format {
    name: "FMU state",
    magic: *b"NDRLFMI2",
    version: 2,
};

/// A saved instance (the target of an `fmi2FMUstate` pointer).
#[derive(Debug, Clone)]
pub struct Snapshot {
    phase: Phase,
    time: f64,
    terminate_requested: bool,
    values: Values,
    model: Option<Vec<u8>>,
}

/// A [`Snapshot`] as serialized, with the GUID of the model it belongs to.
#[derive(Serialize, Deserialize)]
struct Serialized {
    guid: String,
    phase: Phase,
    terminate_requested: bool,
    time: f64,
    values: StoredValues,
    model: Option<Vec<u8>>,
}

impl<M: Model> Component<M> {
    fn no_state(&self, call: Call) -> Option<Status> {
        let caps = M::CAPABILITIES;
        let serializing = matches!(
            call,
            Call::SerializeFmuState | Call::DeSerializeFmuState | Call::SerializedFmuStateSize
        );
        if !caps.get_and_set_state {
            return Some(self.fail(
                call,
                Status::Error,
                "not allowed: the model does not support FMU states (canGetAndSetFMUstate=false)",
            ));
        }
        if serializing && !caps.serialize_state {
            return Some(self.fail(
                call,
                Status::Error,
                "not allowed: the model cannot serialize FMU states (canSerializeFMUstate=false)",
            ));
        }
        self.check(call).err()
    }

    pub(crate) fn get_state(&mut self) -> Result<Snapshot, Status> {
        let call = Call::GetFmuState;
        if let Some(s) = self.no_state(call) {
            return Err(s);
        }
        let model = match self.guarded(|c| c.model.as_ref().map(M::save).transpose()) {
            Ok(m) => m,
            Err(e) => return Err(self.fail(call, Status::Error, &e)),
        };
        Ok(Snapshot {
            phase: self.phase,
            time: self.time,
            terminate_requested: self.terminate_requested,
            values: self.values.clone(),
            model,
        })
    }

    pub(crate) fn set_state(&mut self, snap: &Snapshot) -> Status {
        let call = Call::SetFmuState;
        if let Some(s) = self.no_state(call) {
            return s;
        }
        // A live model is restored in place (it may keep what is not part of its state);
        // otherwise one is built from the bytes. A failed restore leaves the old model.
        let model = self.guarded(|c| match (&snap.model, c.model.take()) {
            (Some(bytes), Some(mut m)) => {
                let env = c.env();
                let restored = m.restore(&snap.values, &env, bytes);
                c.model = Some(m);
                restored.map(|()| c.model.take())
            }
            (Some(bytes), None) => M::load(&snap.values, &c.env(), bytes).map(Some),
            (None, m) => {
                c.model = m;
                Ok(None)
            }
        });
        match model {
            Ok(model) => {
                self.model = model;
                self.phase = snap.phase;
                self.time = snap.time;
                self.terminate_requested = snap.terminate_requested;
                self.values = snap.values.clone();
                Status::Ok
            }
            Err(e) => self.fail(call, Status::Error, &e),
        }
    }

    pub(crate) fn serialize(&self, snap: &Snapshot) -> Result<Vec<u8>, Status> {
        if let Some(s) = self.no_state(Call::SerializeFmuState) {
            return Err(s);
        }
        Ok(FMU_STATE.encode(&Serialized {
            guid: M::info().guid.to_owned(),
            phase: snap.phase,
            terminate_requested: snap.terminate_requested,
            time: snap.time,
            values: snap.values.stored(),
            model: snap.model.clone(),
        }))
    }

    pub(crate) fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot, Status> {
        let call = Call::DeSerializeFmuState;
        if let Some(s) = self.no_state(call) {
            return Err(s);
        }
        self.parse_state(bytes)
            .map_err(|e| self.fail(call, Status::Error, &e))
    }

    fn parse_state(&self, bytes: &[u8]) -> Result<Snapshot, String> {
        let s: Serialized = FMU_STATE.decode(bytes).map_err(|e| e.to_string())?;
        if s.guid != M::info().guid {
            return Err(format!(
                "the {} belongs to another model (GUID {}, this model's {})",
                FMU_STATE.name,
                s.guid,
                M::info().guid
            ));
        }
        let mut values = self.values.clone();
        values
            .restore_stored(s.values)
            .map_err(|e| format!("{}: {e}", FMU_STATE.name))?;
        Ok(Snapshot {
            phase: s.phase,
            time: s.time,
            terminate_requested: s.terminate_requested,
            values,
            model: s.model,
        })
    }
}
