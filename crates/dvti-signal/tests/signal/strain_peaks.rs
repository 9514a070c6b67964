//! Strain peak finding on generated records with known axles, speed and noise (issue 4),
//! including a dead channel, a channel with spikes, a noisy channel and a dropout.

use dvti_signal::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Rail-foot bending influence line of a beam on elastic foundation (Zimmermann):
/// η(ξ) = e^{−|ξ|}(cos ξ − sin|ξ|), ξ = distance / L.
fn eta(xi: f64) -> f64 {
    let a = xi.abs();
    (-a).exp() * (xi.cos() - a.sin())
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

struct Truth {
    speed: f64,
    offsets: Vec<f64>,
    front0: f64,
    amps: Vec<Vec<f64>>, // [channel][axle]
    positions: Vec<f64>,
}

const DEAD: usize = 5;
const SPIKY: usize = 7;
const NOISY: usize = 3;
const GAPPY: usize = 9;

fn generate(seed: u64, speed: f64) -> (StrainRecord, Truth) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let fs = 4800.0;
    let l = 0.8;
    let offsets = vec![0.0, 3.0, 9.9, 12.9, 17.4, 19.9, 35.9, 38.4];
    let positions = vec![0.0, 0.6, 1.2, 1.8, 2.4, 3.0, 4.2, 5.4, 7.2, 9.6, 12.3, 19.2];
    let front0 = -10.0;
    let duration = (10.0 + 19.2 + 38.4 + 10.0) / speed;
    let n = (duration * fs) as usize;
    let mut amps = Vec::new();
    let mut channels = Vec::new();
    for (c, &x) in positions.iter().enumerate() {
        // Static 300 µm/m (loco axles) / 180 µm/m (coach) with ±8 % dynamic variation.
        let a: Vec<f64> = offsets
            .iter()
            .enumerate()
            .map(|(j, _)| {
                (if j < 4 { 300e-6 } else { 180e-6 })
                    * (1.0 + 0.08 * (2.0 * rng.random::<f64>() - 1.0))
            })
            .collect();
        let drift = 15e-6 * (c as f64 - 5.0) / 5.0;
        let sigma = if c == NOISY { 25e-6 } else { 2e-6 };
        let mut eps: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                let sig: f64 = offsets
                    .iter()
                    .zip(&a)
                    .map(|(d, amp)| amp * eta((x - (front0 + speed * t - d)) / l))
                    .sum();
                sig + drift + sigma * gauss(&mut rng)
            })
            .collect();
        if c == DEAD {
            eps.iter_mut().for_each(|v| *v = 0.3e-6 * gauss(&mut rng));
        }
        if c == SPIKY {
            for _ in 0..40 {
                let i = (rng.random::<f64>() * n as f64) as usize % n;
                eps[i] += if rng.random::<f64>() < 0.5 {
                    900e-6
                } else {
                    -900e-6
                };
            }
        }
        if c == GAPPY {
            // Dropout before the train arrives.
            eps[300..420].iter_mut().for_each(|v| *v = f64::NAN);
        }
        amps.push(a);
        channels.push(StrainChannel {
            name: format!("CH{c}"),
            position_m: x,
            location: format!("R {x:.1}"),
            strain: eps,
        });
    }
    (
        StrainRecord {
            sample_rate_hz: fs,
            start_s: 0.0,
            channels,
        },
        Truth {
            speed,
            offsets,
            front0,
            amps,
            positions,
        },
    )
}

#[test]
fn finds_axles_speed_and_flags_bad_channels() {
    let v = 160.0 / 3.6;
    let (rec, truth) = generate(11, v);
    let (a, st) = analyse_strain(&rec, &PeakParams::default()).unwrap();
    println!(
        "speed {:.3} km/h (true 160), residual {:.2e} s, stats {st:?}",
        a.speed.speed_kmh, a.speed.residual_rms_s
    );
    assert_eq!(a.axles, 8, "axle count detected automatically");
    // Speed within 0.2 % (reference: the generating speed).
    assert!(
        (a.speed.speed_m_s / v - 1.0).abs() < 0.002,
        "{}",
        a.speed.speed_m_s
    );
    // Axle layout within 3 cm.
    for (got, want) in a.speed.axle_offsets_m.iter().zip(&truth.offsets) {
        assert!((got - want).abs() < 0.03, "offset {got} vs {want}");
    }
    assert_eq!(a.channels[DEAD].status, ChannelStatus::Dead);
    assert!(a.channels[DEAD].peaks.iter().all(|p| p.is_none()));
    assert_eq!(a.channels[SPIKY].status, ChannelStatus::Spiky);
    assert!(
        a.channels[SPIKY].spikes >= 30,
        "{}",
        a.channels[SPIKY].spikes
    );
    assert_eq!(a.channels[NOISY].status, ChannelStatus::Noisy);
    assert!(!a.channels[NOISY].reference);
    assert_eq!(a.channels[GAPPY].dropouts, 120);
    assert_eq!((st.dead, st.spiky, st.noisy), (1, 1, 1));
    assert_eq!(st.missing_peaks, 0);
    for (c, ch) in a.channels.iter().enumerate() {
        if c == DEAD {
            continue;
        }
        let (tol_t, tol_a) = if c == NOISY {
            (2e-3, 0.25)
        } else {
            (0.5e-3, 0.03)
        };
        for (j, p) in ch.peaks.iter().enumerate() {
            let p = p.unwrap_or_else(|| panic!("{}: axle {j} missing", ch.name));
            let t_true = (truth.positions[c] - truth.front0 + truth.offsets[j]) / truth.speed;
            assert!(
                (p.time_s - t_true).abs() < tol_t,
                "{} axle {j}: t {} vs {t_true}",
                ch.name,
                p.time_s
            );
            // Reference: the noise-free superposed strain at the true peak time (a neighbour
            // axle 2.5 m away adds η(3.1) = −4.5 % of its own amplitude).
            let a_true: f64 = truth
                .offsets
                .iter()
                .zip(&truth.amps[c])
                .map(|(d, amp)| {
                    amp * eta(
                        (truth.positions[c] - (truth.front0 + truth.speed * t_true - d)) / 0.8,
                    )
                })
                .sum();
            // On the noisy channel the raw maximum is biased up by ~2 noise sd; its smoothed
            // peak is the value to use (within 25 %); elsewhere the raw peak is within 3 %.
            let got = if c == NOISY {
                p.strain_smoothed
            } else {
                p.strain
            };
            assert!(
                (got / a_true - 1.0).abs() < tol_a,
                "{} axle {j}: {got} vs {a_true}",
                ch.name
            );
            assert!((p.stress_pa - p.strain * 2.1e11).abs() < 1e-6);
        }
    }
}

#[test]
fn statistics_across_runs() {
    let runs: Vec<StrainAnalysis> = (0..5)
        .map(|s| {
            analyse_strain(
                &generate(100 + s, 44.0 + s as f64).0,
                &PeakParams::default(),
            )
            .unwrap()
            .0
        })
        .collect();
    let loco = [0usize, 1, 2, 3];
    let per_channel = channel_statistics(&runs, Some(&loco)).unwrap();
    // The dead channel has no peaks and is left out.
    assert_eq!(per_channel.len(), 11);
    for s in &per_channel {
        assert_eq!(s.count, 20, "{}", s.key);
        if s.key == format!("CH{NOISY}") {
            // The raw maximum of a channel with 8 % noise reads high by about two noise sd.
            assert!(s.mean_pa > 63e6, "{}", s.mean_pa);
            continue;
        }
        // Loco axles: 300 µm/m ± 8 % uniform ⇒ mean 63 MPa, CV ≈ 8/√3 = 4.6 %.
        assert!(
            (s.mean_pa / 63e6 - 1.0).abs() < 0.05,
            "{} mean {}",
            s.key,
            s.mean_pa
        );
        assert!(
            s.cv_percent > 2.0 && s.cv_percent < 8.0,
            "{} CV {}",
            s.key,
            s.cv_percent
        );
    }
    let per_location = location_statistics(&runs, None).unwrap();
    assert_eq!(per_location.len(), 11);
    assert!(per_location.iter().all(|s| s.count == 40));
}

#[test]
fn opposite_direction_and_bad_input() {
    // Reverse the channel positions: the train now runs towards decreasing position.
    let (mut rec, _) = generate(3, 30.0);
    let max = 19.2;
    rec.channels
        .iter_mut()
        .for_each(|c| c.position_m = max - c.position_m);
    let (a, _) = analyse_strain(&rec, &PeakParams::default()).unwrap();
    assert!(a.speed.speed_m_s < 0.0 && (a.speed.speed_m_s + 30.0).abs() < 0.06);
    // All channels dead: an error naming the problem, no panic.
    let dead = StrainRecord {
        sample_rate_hz: 1000.0,
        start_s: 0.0,
        channels: vec![
            StrainChannel {
                name: "A".into(),
                position_m: 0.0,
                location: "a".into(),
                strain: vec![0.0; 500],
            },
            StrainChannel {
                name: "B".into(),
                position_m: 1.0,
                location: "b".into(),
                strain: vec![f64::NAN; 500],
            },
        ],
    };
    let e = analyse_strain(&dead, &PeakParams::default()).unwrap_err();
    assert!(e.to_string().contains("peak"), "{e}");
    let mismatched = StrainRecord {
        sample_rate_hz: 1000.0,
        start_s: 0.0,
        channels: vec![
            StrainChannel {
                name: "A".into(),
                position_m: 0.0,
                location: "a".into(),
                strain: vec![0.0; 500],
            },
            StrainChannel {
                name: "B".into(),
                position_m: 1.0,
                location: "b".into(),
                strain: vec![0.0; 400],
            },
        ],
    };
    assert!(analyse_strain(&mismatched, &PeakParams::default()).is_err());
}

#[test]
fn misallocated_reference_is_rejected() {
    // Channel 10 is declared 3 m from where it sits (an allocation-file error): its arrival
    // times contradict the others by 67 ms, so the fit drops it and keeps the speed.
    let v = 160.0 / 3.6;
    let (mut rec, _) = generate(21, v);
    rec.channels[10].position_m += 3.0;
    let (a, st) = analyse_strain(&rec, &PeakParams::default()).unwrap();
    assert!(st.rejected_references >= 1, "{st:?}");
    assert!(!a.speed.reference_channels.contains(&"CH10".to_string()));
    assert!(
        (a.speed.speed_m_s / v - 1.0).abs() < 0.002,
        "{}",
        a.speed.speed_m_s
    );
}
