//! Resolution into IR: SI values, imports, `extends` and overrides, studies, vehicles,
//! and the checks that need a whole file. References are the dissertation's numbers
//! (THESIS.md) and hand conversions; tolerances are stated where a value is computed.

use dvti::ir::*;
use dvti::resolve::{check_files, check_source, Checked};

fn ok(paths: &[&str]) -> Checked {
    let c = check_files(paths);
    assert!(
        !c.has_errors(),
        "{}",
        dvti::diag::render_plain(&c.diagnostics)
    );
    c
}

fn src_ok(text: &str) -> Checked {
    let c = check_source("test.dvti", text, None);
    assert!(
        !c.has_errors(),
        "{}",
        dvti::diag::render_plain(&c.diagnostics)
    );
    c
}

fn src_errors(text: &str) -> Vec<String> {
    let c = check_source("test.dvti", text, None);
    assert!(c.has_errors(), "expected errors for:\n{text}");
    c.diagnostics
        .iter()
        .map(|d| format!("{}: {}", d.code, d.message))
        .collect()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

#[test]
fn shipped_files_check_clean() {
    let mut paths: Vec<String> = Vec::new();
    for dir in ["stdlib", "scenarios"] {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().and_then(|x| x.to_str()) == Some("dvti") {
                paths.push(p.to_string_lossy().into_owned());
            }
        }
    }
    paths.sort();
    let refs: Vec<&str> = paths.iter().map(String::as_str).collect();
    let c = ok(&refs);
    assert_eq!(c.modules.len(), paths.len());
    assert!(c.diagnostics.is_empty());
}

#[test]
fn stdlib_rails_are_si() {
    let c = ok(&["stdlib/rails.dvti"]);
    let r = c.modules[0]
        .rails
        .iter()
        .find(|r| r.name == "r60e2")
        .unwrap();
    // E = 210 000 N/mm² = 2.1e11 Pa; I = 3038 cm⁴ = 3.038e-5 m⁴ (THESIS.md Table 1 notes).
    assert!(close(r.youngs_modulus, 2.1e11, 1e-12));
    assert!(close(r.second_moment, 3.038e-5, 1e-12));
    assert!(close(r.mass_per_length, 60.03, 1e-12));
    // Area from mass and density: 60.03 / 7850 m² = 76.47 cm².
    assert!(close(r.area, 60.03 / 7850.0, 1e-12));
    // G = E / (2(1 + ν)), ν = 0.3.
    assert!(close(r.shear_modulus, 2.1e11 / 2.6, 1e-12));
    // 60E1 differs only in I, mass and area; the rest is inherited.
    let e1 = c.modules[0]
        .rails
        .iter()
        .find(|r| r.name == "r60e1")
        .unwrap();
    assert!(close(e1.second_moment, 3.0383e-5, 1e-12));
    assert_eq!(e1.shear_coefficient, r.shear_coefficient);
}

#[test]
fn zimmermann_inputs_reproduce_table1_system_stiffness() {
    let c = ok(&["scenarios/table1_zimmermann.dvti"]);
    let s = c.scenario("table1_zimmermann").unwrap();
    assert_eq!(s.model, Model::ClosedForm);
    let AnalysisKind::Zimmermann(z) = &s.analyses[0].kind else {
        panic!("{:?}", s.analyses)
    };
    assert_eq!(z.wheel_load, 1e5);
    assert!(close(z.spacing, 0.6, 1e-12));
    assert!(close(z.sleeper_area.unwrap(), 0.546, 1e-12));
    let labels: Vec<&str> = z.cases.iter().map(|c| c.label.as_str()).collect();
    assert_eq!(labels, ["soft pad", "stiff pad"]);
    // C = 1/(1/c_pad + 1/c_ballast): Table 1 gives 30.3 and 100 kN/mm (to 0.05 kN/mm).
    let c_kn_mm: Vec<f64> = z
        .cases
        .iter()
        .map(|c| 1.0 / (1.0 / c.pad_stiffness + 1.0 / c.ballast_stiffness) / 1e6)
        .collect();
    assert!((c_kn_mm[0] - 30.3).abs() < 0.05, "{c_kn_mm:?}");
    assert!((c_kn_mm[1] - 100.0).abs() < 0.05, "{c_kn_mm:?}");
}

#[test]
fn db1993_cases_carry_table41_inputs() {
    let c = ok(&["scenarios/table41_dlf.dvti"]);
    let AnalysisKind::Db1993(d) = &c.scenario("table41_dlf").unwrap().analyses[0].kind else {
        panic!()
    };
    let rows: Vec<(&str, f64, f64)> = d
        .cases
        .iter()
        .map(|c| (c.label.as_str(), c.speed * 3.6, c.n))
        .collect();
    let want = [
        ("611", 300.0, 0.10),
        ("522", 250.0, 0.10),
        ("333", 160.0, 0.15),
        ("244", 120.0, 0.20),
        ("154", 80.0, 0.25),
    ];
    for ((l, v, n), (wl, wv, wn)) in rows.iter().zip(want) {
        assert_eq!(*l, wl);
        assert!((v - wv).abs() < 1e-9, "{v} vs {wv}");
        assert_eq!(*n, wn);
    }
    // φ = 1 + (V − 60)/380 and DLF = t·n·φ reproduce Table 41 within 0.07 %: the table's
    // one-decimal rounding, except row 333, printed 56.9 where t·n·φ = 56.84.
    for (c, dlf) in d.cases.iter().zip([49.0, 45.0, 56.9, 69.5, 79.0]) {
        let phi = 1.0 + (c.speed * 3.6 - 60.0) / 380.0;
        let got = d.t * c.n * phi * 100.0;
        assert!((got - dlf).abs() < 0.07, "{} : {got} vs {dlf}", c.label);
    }
}

#[test]
fn speed_ranges_expand() {
    let c = ok(&["scenarios/limit_curve.dvti"]);
    let s = c.scenario("limit_curve").unwrap();
    let AnalysisKind::LimitCurve(l) = &s.analyses[0].kind else {
        panic!()
    };
    let kmh: Vec<f64> = l
        .speeds
        .iter()
        .map(|v| (v * 3.6 * 1e6).round() / 1e6)
        .collect();
    assert_eq!(
        kmh,
        [60.0, 80.0, 100.0, 120.0, 140.0, 160.0, 180.0, 200.0, 220.0, 240.0, 260.0, 280.0, 300.0]
    );
    assert_eq!(l.wheel_load, Some(105e3));
}

#[test]
fn axle_load_written_with_gravity() {
    // 21.5 t · g / 2 = 105.42 kN (standard gravity 9.80665 m/s²).
    let c = src_ok("scenario s {\n  db1993 d {\n    wheel_load = 21.5 t * g / 2\n    case c { speed = 160 km/h\n quality = 0.1 }\n  }\n}\n");
    let AnalysisKind::Db1993(d) = &c.scenario("s").unwrap().analyses[0].kind else {
        panic!()
    };
    assert!(close(d.wheel_load.unwrap(), 21.5e3 * 9.80665 / 2.0, 1e-12));
    assert!(close(d.cases[0].speed, 160.0 / 3.6, 1e-12));
}

#[test]
fn section_tracks_import_and_inherit() {
    let c = ok(&["scenarios/section4_calibration.dvti"]);
    let dis = c.scenario("section4_inside_dissertation").unwrap();
    assert_eq!(dis.model, Model::Static);
    let t = dis.track.as_ref().unwrap();
    assert_eq!(t.name, "section4_inside");
    assert_eq!(t.boundary_seats, 10);
    assert_eq!(t.spacing, Spacing::Uniform(0.6));
    // Ballast spring k = E·A/h = 50 N/mm² · 273 000 mm² / 300 mm = 45.5 kN/mm.
    assert!(close(t.ballast.stiffness, 50e6 * 0.273 / 0.3, 1e-12));
    assert!(close(t.pad.stiffness, 500e6, 1e-12));
    assert_eq!(t.pad.name.as_deref(), Some("zw700"));
    match &t.stiffness.as_ref().unwrap().kind {
        StiffnessKind::Benkelman { file, wheel_load } => {
            assert_eq!(*wheel_load, Some(85e3));
            assert!(file.path.is_file(), "{}", file.path.display());
            assert_eq!(file.written, "../../shared/data/section4_inside.csv");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        t.calibration,
        Some(Calibration::Dissertation {
            tolerance: 1e-5,
            max_iterations: 30
        })
    );
    // The override in the child replaces only the calibration.
    let ls = c.scenario("section4_inside_least_squares").unwrap();
    let t2 = ls.track.as_ref().unwrap();
    assert_eq!(
        t2.calibration,
        Some(Calibration::LeastSquares {
            regularisation: 1e-9,
            max_iterations: 100,
            parameter: CalibratedParameter::Ballast
        })
    );
    assert_eq!(t2.ballast, t.ballast);
    assert_eq!(ls.reports, dis.reports);
}

#[test]
fn locomotive_matches_appendix_26() {
    let c = ok(&["stdlib/vehicles.dvti"]);
    let v = &c.modules[0].vehicles[0];
    assert_eq!(v.bodies.len(), 3);
    assert_eq!(v.wheelsets.len(), 4);
    assert_eq!(v.suspensions.len(), 6);
    // 48 000 + 2·14 800 + 4·1 500 kg = 83.6 t; static wheel load 83.6 t · g / 8 = 102.5 kN.
    assert!(close(v.total_mass(), 83_600.0, 1e-12));
    assert!((v.total_mass() * 9.80665 / 8.0 - 102.48e3).abs() < 10.0);
    let xs: Vec<f64> = v.wheelsets.iter().map(|w| w.x).collect();
    assert_eq!(xs, [6.45, 3.45, -3.45, -6.45]);
    assert!(v
        .wheelsets
        .iter()
        .all(|w| (w.wheel_radius - 0.575).abs() < 1e-12));
    assert_eq!(v.wheelsets[2].carrier, "bogie_rear");
    let sec = v
        .suspensions
        .iter()
        .find(|s| s.name == "secondary_rear")
        .unwrap();
    assert_eq!(sec.lower, "bogie_rear");
    assert_eq!(sec.count, 2);
    assert_eq!(
        sec.law,
        SuspensionLaw::SpringSeriesDamper {
            stiffness: 8.91e6,
            damping: 4.5e4,
            mounting_stiffness: 6.0e6
        }
    );
    let p4 = v
        .suspensions
        .iter()
        .find(|s| s.name == "primary_ws4")
        .unwrap();
    assert_eq!(
        (p4.upper.as_str(), p4.lower.as_str(), p4.x),
        ("bogie_rear", "ws4", -6.45)
    );
    assert_eq!(
        v.contact,
        Contact::Hertz {
            coefficient: 3.86e-8,
            radius_exponent: -0.115
        }
    );
}

#[test]
fn model4_overrides_change_one_value() {
    let c = ok(&["scenarios/model4_section4.dvti"]);
    let a = c.scenario("model4_2012").unwrap();
    let b = c.scenario("model4_2014").unwrap();
    assert_eq!(a.model, Model::Flexible);
    assert!(close(a.speed.unwrap(), 160.0 / 3.6, 1e-12));
    assert_eq!(a.modal_damping, 0.05);
    assert_eq!(a.track_modes, 150);
    assert_eq!(a.filter_cutoff, 20.0);
    assert_eq!(a.track, b.track);
    assert_ne!(a.geometry, b.geometry);
    let GeometryKind::ScaleSd { source, sd } = &b.geometry.as_ref().unwrap().kind else {
        panic!()
    };
    assert!(close(*sd, 0.86e-3, 1e-12));
    let GeometryKind::Psd {
        spectrum,
        seed,
        band,
        step,
        length,
    } = &source.kind
    else {
        panic!()
    };
    assert_eq!((*seed, *length, *step), (2014, 600.0, 0.01));
    assert_eq!(
        *band,
        Band {
            min_wavelength: 0.5,
            max_wavelength: 50.0
        }
    );
    assert_eq!(spectrum.name, "erri_low_vertical");
    assert!(close(spectrum.a, 4.032e-7, 1e-12));
    let g = c.scenario("model4_2012_geometry_only").unwrap();
    assert!(g.track.as_ref().unwrap().stiffness.is_none());
    assert_eq!(g.geometry, a.geometry);
}

#[test]
fn study_runs_are_named_and_materialised() {
    let c = ok(&["scenarios/table37_study.dvti"]);
    let s = c.study("table40_hybrid").unwrap();
    let codes: Vec<&str> = s.runs.iter().map(|r| r.code.as_str()).collect();
    assert_eq!(
        codes,
        [
            "611", "522", "333", "244", "154", "610", "520", "330", "240", "150", "601", "502",
            "303", "204", "104"
        ]
    );
    let r611 = &s.runs[0];
    assert_eq!(r611.scenario.name, "DVTI_611");
    // X = 6: 300 km/h, 800 Hz (Table 37).
    assert!(close(r611.scenario.speed.unwrap(), 300.0 / 3.6, 1e-12));
    assert_eq!(r611.scenario.simulation_frequency, Some(800.0));
    // Y = 1: stand-in scaled to 0.20 mm; Z = 1: stand-in with sd 0.07 mm.
    let GeometryKind::ScaleSd { sd, .. } = &r611.scenario.geometry.as_ref().unwrap().kind else {
        panic!()
    };
    assert!(close(*sd, 0.20e-3, 1e-12));
    let StiffnessKind::StandIn {
        sd, seats, seed, ..
    } = &r611
        .scenario
        .track
        .as_ref()
        .unwrap()
        .stiffness
        .as_ref()
        .unwrap()
        .kind
    else {
        panic!()
    };
    assert!(close(*sd, 0.07e-3, 1e-12));
    assert_eq!((*seats, *seed), (75, 201));
    assert!(r611.scenario.track.as_ref().unwrap().calibration.is_none());
    // Z = 0: uniform track; Y = 0: perfect geometry.
    let r610 = s.runs.iter().find(|r| r.code == "610").unwrap();
    assert!(r610.scenario.track.as_ref().unwrap().stiffness.is_none());
    let r601 = s.runs.iter().find(|r| r.code == "601").unwrap();
    assert!(r601.scenario.geometry.is_none());
    // Z = 2 is the measured section-3 data, calibrated like the base track.
    let r522 = &s.runs[1];
    let t = r522.scenario.track.as_ref().unwrap();
    assert!(matches!(
        t.stiffness.as_ref().unwrap().kind,
        StiffnessKind::Benkelman { .. }
    ));
    assert!(t.calibration.is_some());
    assert_eq!(s.geometries[5].label.as_deref(), Some("akff"));
    // The extending studies replace only the run list.
    let f50 = c.study("figure50_akff").unwrap();
    let codes: Vec<&str> = f50.runs.iter().map(|r| r.code.as_str()).collect();
    assert_eq!(codes, ["160", "260", "360", "460", "560", "660"]);
    let grids = c.study("table38_39_grids").unwrap();
    assert_eq!(grids.runs.len(), 7 * 5 + 7 * 4);
}

#[test]
fn resolution_is_deterministic() {
    let a = ok(&[
        "scenarios/table37_study.dvti",
        "scenarios/model4_section4.dvti",
    ]);
    let b = ok(&[
        "scenarios/table37_study.dvti",
        "scenarios/model4_section4.dvti",
    ]);
    let ja = serde_json::to_string(&a.modules).unwrap();
    let jb = serde_json::to_string(&b.modules).unwrap();
    assert_eq!(ja, jb);
    assert_eq!(a.modules, b.modules);
}

#[test]
fn extends_and_dotted_overrides_in_one_file() {
    let c = src_ok(
        "use stdlib.rails.r60e2\nuse stdlib.sleepers.b70\n\
         track t {\n  rail = r60e2\n  spacing = [600 mm, 650 mm]\n  seats = 3\n  pad { stiffness = 300 kN/mm\n damping = 50 kN*s/m }\n  sleeper = b70\n  ballast { stiffness = 150 kN/mm }\n}\n\
         track u extends t {\n  pad.stiffness = 250 kN/mm\n  sub_ballast_mat { stiffness = 40 kN/mm }\n}\n",
    );
    let m = &c.modules[0];
    let u = m.tracks.iter().find(|t| t.name == "u").unwrap();
    assert_eq!(u.pad.stiffness, 250e6);
    assert_eq!(u.pad.damping, 50e3);
    assert_eq!(u.spacing, Spacing::Bays(vec![0.6, 0.65]));
    assert_eq!(u.sub_ballast_mat.as_ref().unwrap().stiffness, 40e6);
    let t = m.tracks.iter().find(|t| t.name == "t").unwrap();
    assert_eq!(t.pad.stiffness, 300e6);
    assert!(t.sub_ballast_mat.is_none());
}

#[test]
fn names_may_be_used_before_they_are_defined() {
    let c = src_ok("let b = a * 2\nlet a = 3 m\nscenario s {\n  min_length m {\n    car_body_frequency = 1 Hz\n    repeats = 8\n    round_down_to = b\n    speeds = [160 km/h]\n  }\n}\n");
    let AnalysisKind::MinLength(ml) = &c.scenario("s").unwrap().analyses[0].kind else {
        panic!()
    };
    assert_eq!(ml.round_down_to, 6.0);
}

#[test]
fn whole_file_checks_report_every_problem() {
    let errs = src_errors("let a = b\nlet b = a\n");
    assert!(
        errs.iter().any(|e| e.contains("circular_definition")),
        "{errs:?}"
    );

    let errs = src_errors(
        "use stdlib.spectra.erri_low_vertical\nlet g = psd(erri_low_vertical, length = 30 m, step = 0.5 m, seed = 1)\nlet h = psd(erri_low_vertical, length = 30 m, seed = 1)\n",
    );
    assert_eq!(errs.len(), 2, "{errs:?}");
    assert!(
        errs[0].contains("cannot represent wavelengths down to 0.5 m"),
        "{errs:?}"
    );
    assert!(
        errs[1].contains("cannot hold wavelengths up to 50 m"),
        "{errs:?}"
    );

    let errs =
        src_errors("scenario s {\n  limit_curve l {\n    speeds = [50 km/h, 160 km/h]\n  }\n}\n");
    assert!(errs[0].contains("60 to 300 km/h"), "{errs:?}");

    let errs = src_errors("let x = 1 m .. 5 m\nscenario s {\n  wavelength w {\n    frequencies = [1 Hz]\n    speeds = 10 km/h .. 20 km/h\n  }\n}\n");
    assert!(
        errs.iter().any(|e| e.contains("needs a `step`")),
        "{errs:?}"
    );

    let errs = src_errors("scenario s {\n  modal_damping = 120 %\n  wavelength w {\n    frequencies = [1 Hz]\n    speeds = [1 km/h]\n  }\n}\n");
    assert!(errs[0].contains("between 0 and 100 %"), "{errs:?}");

    let errs = src_errors("track t {\n  stiffness = stand_in(sd = 0.2 mm, mean = 1 mm, seats = 75, seed = 1)\n  calibration = dissertation\n}\n");
    assert!(
        errs.iter()
            .any(|e| e.contains("needs measured Benkelman data"))
            || errs.iter().any(|e| e.contains("has no `rail`")),
        "{errs:?}"
    );
    assert!(
        errs.iter().filter(|e| e.contains("missing_field")).count() >= 4,
        "{errs:?}"
    );

    let errs = src_errors("scenario s {\n  model = flexibel\n}\n");
    assert!(errs[0].contains("unknown name `flexibel`"), "{errs:?}");
}

#[test]
fn study_index_out_of_range_names_the_level() {
    let errs = src_errors(
        "use stdlib.spectra.erri_low_vertical\nscenario b {\n  db1993 d {\n    case c { speed = 100 km/h\n quality = good }\n  }\n}\n\
         study s {\n  base = b\n  x { speed = [80 km/h, 120 km/h] }\n  y { geometry = [psd(erri_low_vertical, length = 100 m, seed = 1)] }\n  runs = [\"310\", \"120\", \"61\"]\n}\n",
    );
    assert!(
        errs.iter()
            .any(|e| e.contains("run `310`: there is no speed (X) level 3")),
        "{errs:?}"
    );
    assert!(
        errs.iter()
            .any(|e| e.contains("run `120`: there is no geometry (Y) level 2")),
        "{errs:?}"
    );
    assert!(
        errs.iter().any(|e| e.contains("`61` is not a three-digit")),
        "{errs:?}"
    );
}

#[test]
fn embedded_stdlib_is_the_stdlib_folder() {
    // The binary carries a copy of stdlib/ (include_str!); it must not drift from the folder.
    let mut on_disk: Vec<String> = std::fs::read_dir("stdlib")
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()?.to_str()? == "dvti")
                .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    on_disk.sort();
    let embedded = dvti::resolve::embedded_stdlib();
    let names: Vec<String> = embedded.iter().map(|(n, _)| n.to_string()).collect();
    assert_eq!(names, on_disk);
    for (name, text) in embedded {
        let disk = std::fs::read_to_string(format!("stdlib/{name}.dvti")).unwrap();
        assert_eq!(
            *text, disk,
            "stdlib/{name}.dvti differs from the embedded copy"
        );
    }
}

#[test]
fn embedded_stdlib_gives_the_same_ir() {
    use dvti::resolve::{check_files_with, Stdlib};
    let files = [
        "scenarios/model4_section4.dvti",
        "scenarios/table37_study.dvti",
    ];
    let disk = check_files_with(&files, &Stdlib::Folder("stdlib".into()));
    let embedded = check_files_with(&files, &Stdlib::Embedded);
    assert!(!disk.has_errors() && !embedded.has_errors());
    assert_eq!(disk.modules, embedded.modules);
}

#[test]
fn a_stdlib_folder_can_replace_the_builtin_one() {
    use dvti::resolve::{check_files_with, Stdlib};
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("rails.dvti"),
        "rail test_rail {\n  youngs_modulus = 200 GPa\n  second_moment = 3000 cm^4\n  mass_per_length = 60 kg/m\n  area = 76 cm^2\n  shear_modulus = 80 GPa\n  shear_coefficient = 0.4\n}\n",
    )
    .unwrap();
    let scen = dir.path().join("s.dvti");
    std::fs::write(
        &scen,
        "use stdlib.rails.test_rail\nuse stdlib.rails.r60e2\n",
    )
    .unwrap();
    let c = check_files_with(&[&scen], &Stdlib::Folder(dir.path().into()));
    let msgs: Vec<&str> = c.diagnostics.iter().map(|d| d.message.as_str()).collect();
    assert_eq!(msgs, ["`stdlib.rails` has no `r60e2`"]);
}

#[test]
fn the_documented_example_checks_clean() {
    // The first code block of docs/LANGUAGE.md, resolved as if it sat in scenarios/.
    let doc = std::fs::read_to_string("docs/LANGUAGE.md").unwrap();
    let start = doc.find("```\n").unwrap() + 4;
    let end = start + doc[start..].find("```").unwrap();
    let example = &doc[start..end];
    let c = check_source(
        "example.dvti",
        example,
        Some(std::path::Path::new("scenarios")),
    );
    assert!(
        !c.has_errors(),
        "{}",
        dvti::diag::render_plain(&c.diagnostics)
    );
    let b = c.scenario("model4_2014").unwrap();
    assert_eq!(b.track.as_ref().unwrap().pad.stiffness, 250e6);
    assert_eq!(
        c.scenario("model4_2012")
            .unwrap()
            .track
            .as_ref()
            .unwrap()
            .pad
            .stiffness,
        500e6
    );
    // And it is in canonical form.
    assert_eq!(dvti::syntax::format_source(example).unwrap(), example);
}

#[test]
fn module_imports_and_call_argument_overrides() {
    let c = src_ok(
        "use stdlib.spectra\nuse stdlib.vehicles.locomotive_bobo as loco\n\
         scenario a {\n  model = rigid\n  vehicle = loco\n  speed = 100 km/h\n  geometry = psd(spectra.erri_high_vertical, length = 200 m, seed = 1)\n}\n\
         scenario b extends a {\n  geometry.seed = 7\n  vehicle.car_body.mass = 50 t\n}\n",
    );
    let a = c.scenario("a").unwrap();
    let b = c.scenario("b").unwrap();
    let seed = |s: &Scenario| match &s.geometry.as_ref().unwrap().kind {
        GeometryKind::Psd { seed, spectrum, .. } => (*seed, spectrum.a),
        other => panic!("{other:?}"),
    };
    assert_eq!(seed(a), (1, 1.080e-6));
    assert_eq!(seed(b), (7, 1.080e-6));
    let mass = |s: &Scenario| s.vehicle.as_ref().unwrap().bodies[0].mass;
    assert_eq!((mass(a), mass(b)), (48_000.0, 50_000.0));
}

#[test]
fn long_definition_chains_are_refused_not_overflowed() {
    // 5 000 lets defined through each other: in source order each one is evaluated after
    // the one it names, which is fine; written the other way round, evaluation would recurse
    // 5 000 deep, so it stops at a fixed depth with an error instead of overflowing.
    let forward: String = std::iter::once("let a0 = 1 m\n".to_string())
        .chain((1..5000).map(|k| format!("let a{k} = a{}\n", k - 1)))
        .collect();
    src_ok(&forward);
    let backward: String = (1..5000)
        .rev()
        .map(|k| format!("let a{k} = a{}\n", k - 1))
        .chain(std::iter::once("let a0 = 1 m\n".to_string()))
        .collect();
    let errs = src_errors(&backward);
    assert!(
        errs.iter().all(|e| e.contains("too_deep")),
        "{:?}",
        &errs[..3]
    );
    let pads: String = (1..5000)
        .rev()
        .map(|k| format!("pad p{k} extends p{} {{}}\n", k - 1))
        .chain(std::iter::once(
            "pad p0 {\n  stiffness = 1 kN/mm\n}\n".to_string(),
        ))
        .collect();
    let errs = src_errors(&pads);
    assert!(errs.iter().any(|e| e.contains("too_deep")));
    // Calls nested through lets: each let adds 11 levels of `scale_sd`.
    let mut geo = String::from(
        "use stdlib.spectra.erri_low_vertical\nlet g0 = psd(erri_low_vertical, length = 100 m, seed = 1)\n",
    );
    for k in 1..40 {
        let inner = format!("scale_sd(g{}, 1 mm)", k - 1);
        let wrapped = (0..10).fold(inner, |acc, _| format!("scale_sd({acc}, 1 mm)"));
        geo.push_str(&format!("let g{k} = {wrapped}\n"));
    }
    let errs = src_errors(&geo);
    assert!(errs.iter().any(|e| e.contains("too_deep")));
}
