//! The rig file (SPEC §6): the example rig loads into the expected body (values checked by
//! hand from the file), load -> save -> load gives an equal rig, and every validation error
//! names the item and the field.

mod example;
mod round_trip;
mod support;
mod validation_structure;
mod validation_values;
