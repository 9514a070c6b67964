//! The schema and the IR structs agree: every field a block kind declares is a member of its
//! IR struct (or a declared exception), and every member is a declared field; the examples of
//! the schema type-check.

use crate::ir::schema::BlockSpec;
use crate::ir::{
    ballast_schema, body_schema, layer_schema, mesh_schema, rail_schema, scenario_schema,
    sleeper_schema, spectrum_schema, suspension_schema, track_schema, wheelset_schema,
};
use crate::resolve::check_source;
use serde::Serialize;
use std::collections::BTreeSet;

/// Members of IR structs that no field declares (the block's name, nested analysis blocks, the
/// suspension law the fields select), and fields stored under another member.
const STORED_AS: &[(&str, &str, Option<&str>)] = &[
    ("spectrum", "sd", Some("target_sd")),
    ("wheelset", "wheel_diameter", Some("wheel_radius")),
    ("suspension", "stiffness", Some("law")),
    ("suspension", "damping", Some("law")),
    ("suspension", "mounting_stiffness", Some("law")),
    ("suspension", "damper_curve", Some("law")),
    // Serialised only when written (a report-only field; stage keys stay as they were).
    ("scenario", "reference", None),
];
const NOT_FIELDS: &[&str] = &["name", "analyses"];

fn keys(value: &impl Serialize) -> BTreeSet<String> {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        other => panic!("not a struct: {other:?}"),
    }
}

fn agree(schema: &BlockSpec, value: &impl Serialize) {
    let kind = schema.id();
    let members = keys(value);
    let mut declared = BTreeSet::new();
    for f in schema.fields {
        let stored = STORED_AS
            .iter()
            .find(|(k, n, _)| *k == kind && *n == f.name)
            .map_or(Some(f.name), |(_, _, s)| *s);
        if let Some(s) = stored {
            assert!(
                members.contains(s),
                "`{kind}.{}` is not stored in the IR struct",
                f.name
            );
            declared.insert(s.to_string());
        }
    }
    for m in &members {
        assert!(
            declared.contains(m) || NOT_FIELDS.contains(&m.as_str()),
            "the IR struct of `{kind}` has `{m}`, which its schema does not declare"
        );
    }
}

const SOURCE: &str = r#"
use stdlib.vehicles.locomotive_bobo
use stdlib.spectra.erri_low_vertical
rail r {
  youngs_modulus = 210000 N/mm^2
  second_moment = 3038 cm^4
  mass_per_length = 60.21 kg/m
  area = 76.70 cm^2
  shear_modulus = 80770 N/mm^2
  shear_coefficient = 0.4
}
pad p {
  stiffness = 300 kN/mm
  damping = 50 kN*s/m
}
sleeper s {
  mass = 150 kg
  area = 273000 mm^2
}
track t {
  rail = r
  spacing = 600 mm
  seats = 40
  boundary_seats = 2
  pad = p
  sleeper = s
  ballast {
    stiffness = 150 kN/mm
    damping = 58.8 kN*s/m
    mass = 400 kg
  }
  mesh {
    elements_per_bay = 4
    theory = timoshenko
  }
  overhang = 1.2 m
}
scenario sc {
  vehicle = locomotive_bobo
  track = t
  speed = 160 km/h
  run_length = 50 m
  geometry = psd(erri_low_vertical, length = 100 m, seed = 1)
}
"#;

#[test]
fn schemas_and_ir_structs_declare_the_same_fields() {
    let checked = check_source("schema.dvti", SOURCE, None);
    assert!(!checked.has_errors(), "{:?}", checked.diagnostics);
    let m = &checked.modules[0];
    agree(&rail_schema::BLOCK, &m.rails[0]);
    agree(&layer_schema::BLOCK, &m.pads[0]);
    agree(&sleeper_schema::BLOCK, &m.sleepers[0]);
    let t = &m.tracks[0];
    agree(&track_schema::BLOCK, t);
    agree(&ballast_schema::BLOCK, &t.ballast);
    agree(&mesh_schema::BLOCK, &t.mesh);
    let s = &m.scenarios[0];
    agree(&scenario_schema::BLOCK, s);
    let v = s.vehicle.as_ref().expect("a vehicle");
    agree(&body_schema::BLOCK, &v.bodies[0]);
    agree(&wheelset_schema::BLOCK, &v.wheelsets[0]);
    agree(&suspension_schema::BLOCK, &v.suspensions[0]);
    let spectrum =
        crate::resolve::check_files(&[concat!(env!("CARGO_MANIFEST_DIR"), "/stdlib/spectra.dvti")]);
    agree(&spectrum_schema::BLOCK, &spectrum.modules[0].spectra[0]);
}
