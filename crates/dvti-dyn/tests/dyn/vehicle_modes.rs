//! Vehicle eigenmodes on rigid track vs closed forms, and the Table 33 comparison under the
//! declared interpretations of the appendix-26 per-element values.

use crate::common;

use common::*;
use dvti_dyn::{
    static_wheel_loads_rigid, vehicle_modes, Attachment, Body, Contact, DofKind, DynError, Element,
    ElementLaw, ModalSupport, ModesParams, Vehicle, WheelProfile, GRAVITY,
};

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

/// Eigenfrequencies (Hz) of the symmetric 2×2 problem [[a, b], [c, d]] (ω² eigenvalues).
fn two_dof(a: f64, b: f64, c: f64, d: f64) -> (f64, f64) {
    let tr = a + d;
    let det = a * d - b * c;
    let disc = (tr * tr - 4.0 * det).sqrt();
    (
        ((tr - disc) / 2.0).sqrt() / TWO_PI,
        ((tr + disc) / 2.0).sqrt() / TWO_PI,
    )
}

fn all_interpretations() -> Vec<LocoInterpretation> {
    let mut v = Vec::new();
    for p in [2, 4] {
        for s in [2, 4] {
            for bushing in [false, true] {
                v.push(LocoInterpretation {
                    primary_per_wheelset: p,
                    secondary_per_bogie: s,
                    dampers_per_bogie: 2,
                    bushing_in_series: bushing,
                });
            }
        }
    }
    v
}

fn nearest(freqs: &[f64], target: f64) -> f64 {
    freqs.iter().copied().fold(f64::NAN, |best, f| {
        if best.is_nan() || (f - target).abs() < (best - target).abs() {
            f
        } else {
            best
        }
    })
}

/// With the wheelsets fixed and the secondary suspension at the bogie centres, the
/// undamped problem splits exactly into:
/// - symmetric bounce (car body z + both bogies z in phase): 2 dofs,
///   M·z̈ + 2k_s(z − y) = 0, m·ÿ + k_s(y − z) + k_p·y = 0;
/// - antisymmetric (car body pitch + bogies z in antiphase): I·θ̈ + 2k_s·L(Lθ − y) = 0,
///   m·ÿ + k_s(y − Lθ) + k_p·y = 0;
/// - bogie pitch: I_b·θ̈ + 2k_w·a²·θ = 0 (k_w primary stiffness per wheelset, a = 1.5 m).
///
/// The full model must reproduce those to 1e-9 (relative). Then the comparison with
/// Table 33 is printed for every interpretation; no interpretation is tuned.
#[test]
fn undamped_modes_match_closed_forms_and_table33_comparison() {
    println!(
        "\n{:<44} | {:>16} | {:>16} | {:>16} | {:>16}",
        "interpretation (fixed wheelsets, undamped)",
        "car bounce 2.36",
        "car pitch 1.65",
        "bogie bounce 20.38",
        "bogie pitch 4.57"
    );
    let mut best: Option<(f64, String)> = None;
    for interp in all_interpretations() {
        let v = locomotive_bobo(interp);
        let (modes, stats) = vehicle_modes(&v, &ModesParams::default()).unwrap();
        assert_eq!(stats.free_dofs, 6);
        let f: Vec<f64> = modes.undamped.iter().map(|m| m.frequency_hz).collect();
        let ks = interp.secondary_per_bogie as f64 * KSZ;
        let kw = interp.primary_per_wheelset as f64 * interp.primary_element_stiffness();
        let kp = 2.0 * kw;
        let l = HALF_BOGIE_BASE;
        let (m, mb, i, ib) = (CAR_BODY_MASS, BOGIE_MASS, CAR_BODY_IYY, BOGIE_IYY);
        let (bounce_lo, bounce_hi) = two_dof(2.0 * ks / m, -2.0 * ks / m, -ks / mb, (ks + kp) / mb);
        let (pitch_lo, pitch_hi) = two_dof(
            2.0 * ks * l * l / i,
            -2.0 * ks * l / i,
            -ks * l / mb,
            (ks + kp) / mb,
        );
        let bogie_pitch = (2.0 * kw * HALF_AXLE_BASE * HALF_AXLE_BASE / ib).sqrt() / TWO_PI;
        for (what, exact) in [
            ("symmetric bounce low", bounce_lo),
            ("symmetric bounce high", bounce_hi),
            ("antisymmetric low", pitch_lo),
            ("antisymmetric high", pitch_hi),
            ("bogie pitch", bogie_pitch),
        ] {
            let got = nearest(&f, exact);
            assert!(
                (got - exact).abs() < 1e-9 * exact,
                "{}: {what} {got} Hz vs closed form {exact} Hz",
                interp.describe()
            );
        }
        // Labels: the lowest mode is car body pitch, then car body bounce.
        let label_of = |hz: f64| {
            modes
                .undamped
                .iter()
                .find(|m| (m.frequency_hz - hz).abs() < 1e-9 * hz)
                .map(|m| m.label.clone())
                .unwrap_or_default()
        };
        assert_eq!(label_of(bounce_lo), "car body bounce");
        assert_eq!(label_of(pitch_lo), "car body pitch");
        assert!(label_of(bogie_pitch).ends_with("pitch"));
        let ours = [bounce_lo, pitch_lo, bounce_hi, bogie_pitch];
        let refs = [2.36, 1.65, 20.38, 4.57];
        let cell = |o: f64, r: f64| format!("{o:6.2} ({:+6.1}%)", 100.0 * (o / r - 1.0));
        println!(
            "{:<44} | {} | {} | {} | {}",
            interp.describe(),
            cell(ours[0], refs[0]),
            cell(ours[1], refs[1]),
            cell(ours[2], refs[2]),
            cell(ours[3], refs[3])
        );
        // Closeness over the three modes a plain reading can give (bogie bounce excluded,
        // see below) by RMS relative error.
        let rms = ((0..4)
            .filter(|&k| k != 2)
            .map(|k| (ours[k] / refs[k] - 1.0).powi(2))
            .sum::<f64>()
            / 3.0)
            .sqrt();
        if best.as_ref().is_none_or(|b| rms < b.0) {
            best = Some((rms, interp.describe()));
        }
    }
    let (rms, which) = best.unwrap();
    println!(
        "closest interpretation (car bounce, car pitch, bogie pitch): {which}, RMS {:.1} %",
        100.0 * rms
    );
    println!(
        "bogie bounce: no interpretation reaches 20.38 Hz; it would need ≈ 2.4e8 N/m of primary \
         stiffness per bogie (≈ 97 × KPz)."
    );
    assert_eq!(which, LocoInterpretation::closest().describe());
    assert!(rms < 0.05, "closest interpretation RMS {rms}");
}

/// Damped modes of the closest interpretation (printed), and the damped eigenvalue of a
/// single mass on a spring k ∥ (k_m in series with c) checked against its characteristic
/// polynomial c·m·s³ + k_m·m·s² + (k + k_m)·c·s + k·k_m = 0.
#[test]
fn damped_modes_and_three_parameter_closed_form() {
    let v = locomotive_bobo(LocoInterpretation::closest());
    for support in [
        ModalSupport::FixedWheelsets,
        ModalSupport::LinearisedHertz(WheelProfile::Worn),
    ] {
        let (modes, stats) = vehicle_modes(&v, &ModesParams { support }).unwrap();
        println!(
            "\n{support:?}: {} free dofs, state size {}",
            stats.free_dofs, stats.state_size
        );
        println!(
            "{:<22} {:>9} {:>9} {:>8}",
            "mode", "f (Hz)", "fd (Hz)", "ζ (%)"
        );
        for m in &modes.damped {
            println!(
                "{:<22} {:>9.3} {:>9.3} {:>8.2}",
                m.label,
                m.frequency_hz,
                m.damped_frequency_hz,
                100.0 * m.damping_ratio
            );
            // Bogie pitch has no damper acting on it (no primary damper, secondary at the
            // bogie centre): ζ = 0 to rounding.
            assert!(
                m.damping_ratio > -1e-9 && m.damping_ratio < 1.0,
                "{}: ζ = {}",
                m.label,
                m.damping_ratio
            );
        }
        println!("relaxation times (s): {:?}", modes.relaxation_times);
        // Car body bounce is lightly damped by the secondary dampers. Hand check of the
        // symmetric mode: bogie amplitude y = 1 − ω²M/(2k_s) = 0.72, secondary stroke 0.28,
        // ζ ≈ Σc·Δ²/(2ω·M_modal) = 2·9e4·0.28²/(2·14.4·(48 000 + 2·14 800·0.72²)) ≈ 0.77 %
        // (Km in series lowers it slightly). Table 33 lists 3.22 %: the dissertation's model
        // must hold damping the appendix does not give (e.g. the primary damper curve).
        let cb = modes
            .damped
            .iter()
            .find(|m| m.label == "car body bounce")
            .unwrap();
        if support == ModalSupport::FixedWheelsets {
            assert!(
                (cb.damping_ratio - 0.0077).abs() < 0.0010,
                "ζ = {}",
                cb.damping_ratio
            );
        }
        println!(
            "car body bounce ζ = {:.2} % (Table 33: 3.22 %)",
            100.0 * cb.damping_ratio
        );
    }

    // Single mass with a 3-parameter suspension to a fixed wheelset.
    let (m, km, c) = (10_000.0, 3.0e6, 2.0e4);
    let k = 1.0e6 + 2.0; // the bounce spring plus the two pitch springs
    let single = Vehicle {
        name: "three-parameter".into(),
        bodies: vec![
            Body::rigid("mass", m, 1.0, 0.0),
            Body::wheelset(
                "ws",
                1000.0,
                0.0,
                vec![Contact {
                    name: "w".into(),
                    rail: 0,
                    dy: 0.0,
                    wheel_radius: 0.5,
                }],
            ),
        ],
        elements: vec![
            Element {
                name: "spring".into(),
                upper: Attachment::at(0, 0.0),
                lower: Attachment::at(1, 0.0),
                law: ElementLaw::Spring { stiffness: 1.0e6 },
            },
            // Two weak springs at ±1 m hold the pitch without coupling it to bounce.
            Element {
                name: "pitch spring front".into(),
                upper: Attachment::at(0, 1.0),
                lower: Attachment::at(1, 0.0),
                law: ElementLaw::Spring { stiffness: 1.0 },
            },
            Element {
                name: "pitch spring rear".into(),
                upper: Attachment::at(0, -1.0),
                lower: Attachment::at(1, 0.0),
                law: ElementLaw::Spring { stiffness: 1.0 },
            },
            Element {
                name: "maxwell".into(),
                upper: Attachment::at(0, 0.0),
                lower: Attachment::at(1, 0.0),
                law: ElementLaw::SeriesSpringDamper {
                    mounting_stiffness: km,
                    damping: c,
                },
            },
        ],
        model_roll: false,
    };
    let (modes, _) = vehicle_modes(&single, &ModesParams::default()).unwrap();
    let bounce = modes
        .damped
        .iter()
        .find(|d| d.kind == DofKind::Bounce)
        .unwrap();
    let w = TWO_PI * bounce.frequency_hz;
    let (re, im) = (
        -bounce.damping_ratio * w,
        TWO_PI * bounce.damped_frequency_hz,
    );
    // Evaluate the cubic at s = re + i·im.
    let (s2r, s2i) = (re * re - im * im, 2.0 * re * im);
    let (s3r, s3i) = (s2r * re - s2i * im, s2r * im + s2i * re);
    let pr = c * m * s3r + km * m * s2r + (k + km) * c * re + k * km;
    let pi = c * m * s3i + km * m * s2i + (k + km) * c * im;
    let scale = k * km;
    assert!(
        (pr * pr + pi * pi).sqrt() < 1e-8 * scale,
        "characteristic polynomial residual {pr} + {pi}i (scale {scale})"
    );
    // Bounds: between √(k/m) (damper free) and √((k+km)/m) (damper locked).
    assert!(w > (k / m).sqrt() && w < ((k + km) / m).sqrt());
    // The damper relaxation time appears as a real eigenvalue.
    assert_eq!(modes.relaxation_times.len(), 1);
}

/// Static wheel loads on rigid rails: statically determinate and symmetric, each wheel
/// carries an eighth of the weight, (48 000 + 2·14 800 + 4·1 500)·9.81/8 = 102.5 kN.
#[test]
fn static_wheel_loads_are_an_eighth_of_the_weight() {
    let v = locomotive_bobo(LocoInterpretation::closest());
    let loads = static_wheel_loads_rigid(&v).unwrap();
    let expect = 83_600.0 * GRAVITY / 8.0;
    assert_eq!(loads.len(), 8);
    for p in loads {
        assert!((p - expect).abs() < 1e-9 * expect, "{p} vs {expect}");
    }
}

/// A body connected to nothing is an error that names it.
#[test]
fn disconnected_body_is_named() {
    let mut v = locomotive_bobo(LocoInterpretation::closest());
    v.bodies.push(Body::rigid("loose box", 100.0, 10.0, 0.0));
    match v.validate() {
        Err(DynError::Body { body, what }) => {
            assert_eq!(body, "loose box");
            assert!(what.contains("connected to nothing"));
        }
        other => panic!("expected a body error, got {other:?}"),
    }
    // A group of bodies that reaches no wheelset floats.
    let mut v = locomotive_bobo(LocoInterpretation::closest());
    v.bodies.push(Body::rigid("a", 100.0, 10.0, 0.0));
    v.bodies.push(Body::rigid("b", 100.0, 10.0, 0.0));
    let n = v.bodies.len();
    v.elements.push(Element {
        name: "a-b".into(),
        upper: Attachment::at(n - 2, 0.0),
        lower: Attachment::at(n - 1, 0.0),
        law: ElementLaw::Spring { stiffness: 1e5 },
    });
    assert!(matches!(v.validate(), Err(DynError::Body { body, .. }) if body == "a"));
    // Bad element values name the element.
    let mut v = locomotive_bobo(LocoInterpretation::closest());
    v.elements[0].law = ElementLaw::Spring { stiffness: -1.0 };
    assert!(
        matches!(v.validate(), Err(DynError::Element { element, .. }) if element.contains("secondary spring"))
    );
    let mut v = locomotive_bobo(LocoInterpretation::closest());
    v.elements[0].law = ElementLaw::DamperTable {
        velocity: vec![-1.0, 0.0, 1.0],
        force: vec![-5.0, 1.0, 4.0],
    };
    assert!(v.validate().is_err());
}
