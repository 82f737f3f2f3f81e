use super::*;

fn stored() -> StoredPlan {
    StoredPlan {
        fingerprint: 0xdead_beef_0123_4567,
        scan_origin: [1e6, -2.5, 0.0],
        spacing: 0.000_499_1,
        h: 1.5 * 0.000_499_1,
        h_min: 0.000_748_65,
        h_max: 0.000_748_7,
        samples: 362_272,
        range_maps: 10,
        plan: TilePlan {
            setup: FieldSetup {
                origin: [-0.1 / 3.0, 1e-17, 12_345.678_901_234_5],
                voxel: 0.000_548_999_1,
                support: SupportParams {
                    min_weight_sum: 1.0 / 7.0,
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
                },
            },
            dilate: 2,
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
        },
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
    write_plan(&work, &s).unwrap();
    assert_same(&read_plan(&work).unwrap(), &s);
    // One bit off is seen.
    let mut other = s.clone();
    other.h_min = f32::from_bits(other.h_min.to_bits() + 1);
    assert_ne!(format!("{other:?}"), format!("{s:?}"));
    // The other operator, no quality trim, no tiles.
    s.plan.setup.operator = OperatorKind::Surfel;
    s.plan.min_quality = None;
    s.plan.tiles.clear();
    write_plan(&work, &s).unwrap();
    assert_same(&read_plan(&work).unwrap(), &s);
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
    assert!(e.contains("plan.txt: line 11: voxel: 'x0.000548"), "{e}");
    let e = damaged("support ", "support 1 ");
    assert!(e.contains("line 12: support needs 2 values"), "{e}");
    let e = damaged("operator imls", "operator rimls");
    assert!(
        e.contains("line 13: operator 'rimls': expected surfel or imls"),
        "{e}"
    );
    let e = damaged("operator imls", "operator apss");
    assert!(
        e.contains("line 13: operator 'apss': expected surfel or imls"),
        "{e}"
    );
    let e = damaged("tile 2 -3 0 5 0", "tile 2 -3 0 5");
    assert!(e.contains("line 22: tile needs 5 numbers"), "{e}");
    let e = damaged("tile -1 0 7", "tile -1 z 7");
    assert!(e.contains("line 21: tile: invalid digit"), "{e}");
    let e = damaged("fingerprint dead", "fingerprint zead");
    assert!(e.contains("line 2: fingerprint: not hex"), "{e}");
    let e = damaged("h_max ", "hmax ");
    assert!(e.contains("line 0: missing line 'h_max'"), "{e}");
    let e = damaged("tiles 2", "tiles 3");
    assert!(e.contains("line 0: 2 tile lines for 'tiles 3'"), "{e}");
    let e = damaged("rangefuse-plan 1", "something else");
    assert!(e.contains("line 1: not a rangefuse plan"), "{e}");
}
