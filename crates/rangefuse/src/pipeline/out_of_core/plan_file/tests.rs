use super::*;
use crate::pipeline::SmoothingMode;

/// Options from `(name, value)` pairs.
fn options(pairs: &[(&str, &str)]) -> ReconstructOptions {
    let mut o = ReconstructOptions::new();
    for (n, v) in pairs {
        o.set(n, v).unwrap();
    }
    o
}

/// A plan whose options (lines 3 to 7) agree with its setup (the operator, the quality
/// trim).
fn stored() -> StoredPlan {
    StoredPlan {
        fingerprint: 0xdead_beef_0123_4567,
        options: options(&[
            ("min_quality", "0.25"),
            ("operator", "imls"),
            ("weights", "geodesic"),
            ("smoothing", "2"),
            ("resolution", "300"),
        ]),
        scan_origin: [1e6, -2.5, 0.0],
        spacing: 0.000_499_1,
        h: 1.5 * 0.000_499_1,
        h_min: 0.000_748_65,
        h_max: 0.000_748_7,
        samples: 362_272,
        range_maps: 10,
        color: Some(PlanColor {
            source: ColorSource::Rgb,
            range_maps: 7,
            samples: 300_000,
            intensity_range: None,
        }),
        registration: PlanRegistration {
            mode: AlignMode::Auto,
            ..Default::default()
        },
        misalignment: None,
        support: None,
        plan: TilePlan {
            setup: FieldSetup {
                origin: [-0.1 / 3.0, 1e-17, 12_345.678_901_234_5],
                voxel: 0.000_548_999_1,
                support: SupportParams {
                    min_weight_sum: 1.0 / 7.0,
                    min_relative: 0.2 / 3.0,
                    max_nearest: 2.0f64.sqrt(),
                },
                operator: OperatorKind::Imls,
                operators: crate::mls::OperatorParams {
                    surfel: SurfelParams {
                        c: 0.1 + 0.2,
                        tolerance: 1e-300,
                        max_iterations: 17,
                        far: 0.001,
                        max_travel: 0.003_3,
                    },
                    rimls: crate::mls::RimlsParams::default(),
                    features: crate::mls::FeatureParams::default(),
                },
            },
            dilate: 2,
            wide: None,
            tile_bricks: 3,
            halo: 0.008_24,
            tiles: vec![
                TileSpec {
                    key: [-1, 0, 7],
                    samples: 100,
                    own_samples: 40,
                },
                TileSpec {
                    key: [2, -3, 0],
                    samples: 5,
                    own_samples: 0,
                },
            ],
            estimated_bytes: u64::MAX - 1,
            min_quality: Some(0.25),
            trim: None,
            extractor: Default::default(),
            extractors: Default::default(),
        },
    }
}

/// The `smoothing` record the options of `s` call for: a measured choice for
/// `smoothing auto` (the default) when it has none, none for a fixed smoothing.
fn fit_support(s: &mut StoredPlan) {
    if s.options.build().unwrap().smoothing == SmoothingMode::Auto {
        if s.support.is_none() {
            s.support = Some(NoiseSupport::new(1.25, Some(1e-4), s.spacing, 7));
        }
    } else {
        s.support = None;
    }
}

/// Every field of `a` equals the one of `b`, bit for bit: `Debug` prints every field,
/// floats in their shortest round-trip form, so that equal texts are equal bits (and a
/// field added to the plan is compared without a change here).
fn assert_same(a: &StoredPlan, b: &StoredPlan) {
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}

#[test]
fn plan_file_round_trips_every_field() {
    let dir = tempfile::tempdir().unwrap();
    let work = WorkDir::new(dir.path());
    let mut s = stored();
    fit_support(&mut s);
    write_plan(&work, &s).unwrap();
    assert_same(&read_plan(&work).unwrap(), &s);
    // One bit off is seen.
    let mut other = s.clone();
    other.h_min = f32::from_bits(other.h_min.to_bits() + 1);
    assert_ne!(format!("{other:?}"), format!("{s:?}"));
    // The options come back in the canonical order.
    let text = std::fs::read_to_string(work.plan()).unwrap();
    let lines: Vec<&str> = text.lines().skip(2).take(5).collect();
    assert_eq!(
        lines,
        [
            "option resolution 300",
            "option smoothing 2",
            "option operator imls",
            "option weights geodesic",
            "option min_quality 0.25",
        ]
    );
    // The other operator, no quality trim, no tiles; the options of the CLI's defaults.
    s.plan.setup.operator = OperatorKind::Surfel;
    s.plan.min_quality = None;
    s.plan.trim = Some(2.5);
    s.plan.tiles.clear();
    s.options = options(&[
        ("operator", "surfel"),
        ("weights", "all"),
        ("extractor", "mc"),
        ("color", "intensity"),
        ("trim", "2.5"),
    ]);
    s.color = Some(PlanColor {
        source: ColorSource::Intensity,
        range_maps: 2,
        samples: 12,
        intensity_range: Some((0.1 + 0.2, 4095.0)),
    });
    fit_support(&mut s);
    write_plan(&work, &s).unwrap();
    assert_same(&read_plan(&work).unwrap(), &s);
    // `smoothing auto`: what it measured and chose, bit for bit, and the fallback.
    s.options.set("smoothing", "auto").unwrap();
    for support in [
        NoiseSupport::new(1.0 / 3.0 + 1.0, Some(0.1 + 0.2), s.spacing, 23),
        NoiseSupport::new(1.5, None, s.spacing, 0),
    ] {
        s.support = Some(support);
        fit_support(&mut s);
        write_plan(&work, &s).unwrap();
        assert_same(&read_plan(&work).unwrap(), &s);
    }
    // A fixed smoothing with an `auto` line, and the other way round, are refused.
    let text = std::fs::read_to_string(work.plan()).unwrap();
    std::fs::write(
        work.plan(),
        text.replace("\noption smoothing auto", "\noption smoothing 2"),
    )
    .unwrap();
    let e = read_plan(&work).unwrap_err().to_string();
    assert!(
        e.contains("smoothing auto, but the options give smoothing fixed"),
        "{e}"
    );
    std::fs::write(
        work.plan(),
        text.replace("\nsmoothing auto 1.5 0 none", "\nsmoothing fixed"),
    )
    .unwrap();
    let e = read_plan(&work).unwrap_err().to_string();
    assert!(
        e.contains("smoothing fixed, but the options give smoothing auto"),
        "{e}"
    );
    s.options = options(&[
        ("operator", "surfel"),
        ("weights", "all"),
        ("extractor", "mc"),
        ("color", "intensity"),
        ("trim", "2.5"),
    ]);
    s.support = None;
    // A refined registration: the motions (of the range maps moved) and the dropped
    // pairs, bit for bit.
    s.options = options(&[("align", "on"), ("color", "intensity")]);
    s.plan.trim = None;
    let r = crate::linalg::rotation_from_vector([1e-3, -2e-4, 0.1 / 3.0]);
    s.registration = PlanRegistration {
        mode: AlignMode::On,
        refined: true,
        motions: (0..10)
            .map(|k| match k {
                3 => Motion::about(r, [1.0, 2.0, 3.0], [1e-5, 0.0, -2.5e-4]),
                7 => Motion {
                    t: [0.1, 0.2, 0.3],
                    ..Motion::identity()
                },
                _ => Motion::identity(),
            })
            .collect(),
        dropped: vec![(2, 3), (0, 9)],
    };
    fit_support(&mut s);
    write_plan(&work, &s).unwrap();
    assert_same(&read_plan(&work).unwrap(), &s);
    let text = std::fs::read_to_string(work.plan()).unwrap();
    assert!(
        text.contains("registration on refined\nmotion 3 "),
        "{text}"
    );
    assert!(
        text.contains("\nmotion 7 1 0 0 0 1 0 0 0 1 0.1 0.2 0.3\n"),
        "{text}"
    );
    assert!(
        text.contains("\ndropped 2 3\ndropped 0 9\ntiles 0\n"),
        "{text}"
    );
    // Adaptive support: the measure's figures.
    s.options = options(&[
        ("align", "on"),
        ("color", "intensity"),
        ("adaptive", "true"),
    ]);
    s.misalignment = Some(PlanMisalignment {
        measured: 36_000,
        spread: 320_000,
        from_leaf: 5,
        from_nearest: 1,
        blocks: 8,
        retried: 12,
        largest: 90_001,
    });
    fit_support(&mut s);
    write_plan(&work, &s).unwrap();
    assert_same(&read_plan(&work).unwrap(), &s);
    let text = std::fs::read_to_string(work.plan()).unwrap();
    assert!(
        text.ends_with(
            "\nmisalignment 36000 320000 5 1 8 12 90001\nsmoothing auto 1.25 7 0.0001\n"
        ),
        "{text}"
    );
    s.misalignment = None;
    s.options = options(&[("color", "intensity")]);
    s.registration = PlanRegistration {
        mode: AlignMode::Auto,
        refined: false,
        motions: Vec::new(),
        dropped: Vec::new(),
    };
    fit_support(&mut s);
    write_plan(&work, &s).unwrap();
    assert_same(&read_plan(&work).unwrap(), &s);
    // No option at all: the library's defaults; no colour.
    s.options = ReconstructOptions::new();
    s.color = None;
    s.plan.trim = None;
    fit_support(&mut s);
    write_plan(&work, &s).unwrap();
    let back = read_plan(&work).unwrap();
    assert_same(&back, &s);
    assert!(back.options.entries().is_empty());
}

/// The error reading the plan of `stored()` with `from` replaced by `to`.
fn damaged(from: &str, to: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let work = WorkDir::new(dir.path());
    write_plan(&work, &stored()).unwrap();
    let text = std::fs::read_to_string(work.plan()).unwrap();
    assert!(text.contains(from), "{from}");
    std::fs::write(work.plan(), text.replacen(from, to, 1)).unwrap();
    read_plan(&work).unwrap_err().to_string()
}

#[test]
fn a_damaged_plan_is_one_error_naming_the_line() {
    let e = damaged("voxel 0.", "voxel x0.");
    assert!(e.contains("plan.txt: line 17: voxel: 'x0.000548"), "{e}");
    let e = damaged("support ", "support 1 ");
    assert!(e.contains("line 18: support needs 3 values"), "{e}");
    // The setup's operator line, not the option's.
    let e = damaged("\noperator imls", "\noperator rimls");
    assert!(
        e.contains("line 19: operator rimls, but the options give operator imls"),
        "{e}"
    );
    let e = damaged("\noperator imls", "\noperator apss");
    assert!(
        e.contains("line 19: operator 'apss': expected surfel, imls, rimls or auto"),
        "{e}"
    );
    let e = damaged("tile 2 -3 0 5 0", "tile 2 -3 0 5");
    assert!(e.contains("line 29: tile needs 5 numbers"), "{e}");
    let e = damaged("tile -1 0 7", "tile -1 z 7");
    assert!(e.contains("line 28: tile: invalid digit"), "{e}");
    let e = damaged("fingerprint dead", "fingerprint zead");
    assert!(e.contains("line 2: fingerprint: not hex"), "{e}");
    let e = damaged("h_max ", "hmax ");
    assert!(e.contains("line 0: missing line 'h_max'"), "{e}");
    let e = damaged("tiles 2", "tiles 3");
    assert!(e.contains("line 0: 2 tile lines for 'tiles 3'"), "{e}");
    let e = damaged("rangefuse-plan 6", "something else");
    assert!(e.contains("line 1: not a rangefuse plan"), "{e}");
    let e = damaged("rangefuse-plan 6", "rangefuse-plan 1");
    assert!(
        e.contains("line 1: a plan of version 1, this version reads 'rangefuse-plan 6'"),
        "{e}"
    );
}

/// A hand-edited option is refused as the options builder refuses it, on its line.
#[test]
fn a_bad_option_line_is_the_builders_error_naming_the_line() {
    let e = damaged("option weights geodesic", "option weight geodesic");
    assert!(
        e.ends_with("plan.txt: line 6: unknown option weight"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "{e}");
    let e = damaged("option smoothing 2", "option smoothing wide");
    assert!(
        e.ends_with("line 4: parameter smoothing = 'wide': expected a number or 'auto'"),
        "{e}"
    );
    let e = damaged("option weights geodesic", "option weights most");
    assert!(e.contains("line 6: parameter weights = 'most'"), "{e}");
    let e = damaged("option smoothing 2", "option smoothing -1");
    assert!(e.contains("line 4: parameter smoothing = -1"), "{e}");
    // A cross-option rule names the line of the option without effect.
    let e = damaged("option weights geodesic", "option sigma_r 0.5");
    assert!(e.ends_with("line 6: sigma_r needs operator=rimls"), "{e}");
    let e = damaged("option smoothing 2", "option smoothing 2 3");
    assert!(
        e.ends_with("line 4: option needs a name and a value"),
        "{e}"
    );
    let e = damaged("option weights geodesic", "option smoothing 3");
    assert!(
        e.ends_with("line 6: option smoothing is given on line 4 already"),
        "{e}"
    );
    // Adaptive support needs the measure's line, and the line needs the option.
    let e = damaged("option weights geodesic", "option adaptive true");
    assert!(
        e.ends_with("line 30: misalignment none, but the options give adaptive true"),
        "{e}"
    );
    let e = damaged("misalignment none", "misalignment 1 2 3 4 5 6 7");
    assert!(
        e.ends_with("line 30: misalignment 1 2 3 4 5 6 7, but the options give adaptive false"),
        "{e}"
    );
    let e = damaged("misalignment none", "misalignment 1 2");
    assert!(e.contains("line 30: misalignment needs 'none' or"), "{e}");
    // An operator the tiled path runs, but not the one the set-up was derived with.
    let e = damaged("option operator imls", "option operator rimls");
    assert!(
        e.contains("line 19: operator imls, but the options give operator rimls"),
        "{e}"
    );
    // Extended Marching Cubes runs in tiles, over a wider halo than the one this plan
    // was made with: the halo line names what the options need.
    let e = damaged("option weights geodesic", "option extractor emc");
    assert!(e.contains("line 23: halo 0.00824, less than the "), "{e}");
    assert!(e.ends_with("(operator imls, extractor emc)"), "{e}");
    // The registration's record agrees with the options' mode, and is well formed.
    let e = damaged("option weights geodesic", "option align on");
    assert!(
        e.ends_with("line 26: registration auto, but the options give align on"),
        "{e}"
    );
    let e = damaged("registration auto kept", "registration on kept");
    assert!(e.contains("line 26: registration needs 'off'"), "{e}");
    let e = damaged(
        "registration auto kept",
        "registration auto kept\ndropped 0 1",
    );
    assert!(
        e.ends_with("line 27: dropped needs two range maps of a refined plan"),
        "{e}"
    );
    // The setup that follows from the options agrees with them.
    let e = damaged("option operator imls", "option operator surfel");
    assert!(
        e.ends_with("line 19: operator imls, but the options give operator surfel"),
        "{e}"
    );
    let e = damaged("option min_quality 0.25", "option min_quality 0.5");
    assert!(
        e.ends_with("line 25: min_quality 0.25, but the options give min_quality 0.5"),
        "{e}"
    );
    // The colour found agrees with the colour asked for, and is well formed.
    let e = damaged("color rgb 7 300000", "color intensity 7 300000");
    assert!(
        e.ends_with("line 15: color intensity, but the options give color auto"),
        "{e}"
    );
    let e = damaged("color rgb 7 300000", "color rgb 7");
    assert!(e.contains("line 15: color needs 'none'"), "{e}");
    let e = damaged("color rgb 7 300000", "color rgb 7 x");
    assert!(e.ends_with("line 15: color: 'x' is not a number"), "{e}");
    let e = damaged("option weights geodesic", "option color none");
    assert!(
        e.ends_with("line 15: color rgb, but the options give color none"),
        "{e}"
    );
}
