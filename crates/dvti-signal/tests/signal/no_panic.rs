//! Property tests: arbitrary (including non-finite) inputs give `Ok` or `Err`, never a panic.

use dvti_signal::*;
use proptest::prelude::*;

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        2000 => -1e3f64..1e3,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        200 => Just(0.0),
    ]
}

fn positive() -> impl Strategy<Value = f64> {
    prop_oneof![4 => 0.001f64..2.0, 1 => any_f64()]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn filters_and_spectra_never_panic(x in prop::collection::vec(any_f64(), 0..300), fs in prop_oneof![4 => 10.0f64..5000.0, 1 => any_f64()], fc in positive(), order in 0usize..30) {
        let spec = ButterworthSpec { order, kind: FilterKind::LowPass { cutoff_hz: fc }, sample_rate_hz: fs };
        if let Ok(sos) = design(&spec) {
            let _ = filtfilt(&sos, &x, &FiltfiltParams::default());
            let _ = sos.filter(&x);
        }
        let _ = energy_spectral_density(&x, fs, Detrend::Linear);
        let _ = welch(&x, fs, &WelchParams { segment_len: 16, ..Default::default() });
        let _ = summary("x", &x);
        let _ = moving_sd(&x, 5);
        let _ = histogram(&x, &[-10.0, 0.0, 10.0]);
        let _ = integrate_trapezoid(&x, fs, Detrend::Linear);
        let _ = integrate_frequency_domain(&x, fs, 1.0);
    }

    #[test]
    fn profiles_and_chords_never_panic(x in prop::collection::vec(any_f64(), 0..400), step in positive(), a in positive(), b in positive(), from in any_f64(), to in any_f64()) {
        if let Ok(p) = Profile::new(0.0, step, x.clone()) {
            let chord = Chord { rear_m: a, front_m: b };
            let _ = versine(&p, &chord);
            let _ = reconstruct(&p, &chord, &ReconstructParams::default());
            let _ = cut(&p, from, to);
            let _ = ramp_in(&p, a);
            let _ = scale_to_sd(&p, b);
            let _ = resample_linear(&p, from, step, 10);
            let _ = sum_profiles(&[&p, &p]);
        }
    }

    #[test]
    fn strain_analysis_never_panics(chans in prop::collection::vec(prop::collection::vec(any_f64(), 0..200), 0..5), pos in prop::collection::vec(any_f64(), 5), fs in prop_oneof![4 => 100.0f64..5000.0, 1 => any_f64()], axles in prop::option::of(0usize..10)) {
        let channels = chans
            .into_iter()
            .enumerate()
            .map(|(i, strain)| StrainChannel { name: format!("c{i}"), position_m: pos[i], location: String::new(), strain })
            .collect();
        let rec = StrainRecord { sample_rate_hz: fs, start_s: 0.0, channels };
        let params = PeakParams { expected_axles: axles, ..Default::default() };
        let _ = analyse_strain(&rec, &params);
    }
}
