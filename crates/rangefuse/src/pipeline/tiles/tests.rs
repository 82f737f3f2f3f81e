use super::*;
use crate::mls::{OperatorKind, SupportParams, SurfelParams};

#[test]
fn every_tile_whose_halo_holds_a_point_is_visited() {
    let setup = FieldSetup {
        origin: [-0.3, 0.1, 0.0],
        voxel: 0.01,
        support: SupportParams::for_spacing(0.01, 0.015, 0.2),
        operator: OperatorKind::Surfel,
        operators: crate::mls::OperatorParams {
            surfel: SurfelParams {
                far: 0.02,
                max_travel: 0.02 + 0.045,
                ..Default::default()
            },
            ..Default::default()
        },
    };
    let h = crate::pipeline::scale::tile_halo(
        setup.operator,
        setup.operators.surfel.max_travel,
        0.015,
        1,
        setup.voxel,
    );
    // Kernel 3 h, travel and the candidates' reach around the iterate (0.75 h), one
    // cell of margin.
    assert!(
        (h - (0.045 + 0.065 + 0.75 * 0.015 + 0.01)).abs() < 1e-12,
        "{h}"
    );
    let plan = TilePlan {
        setup,
        dilate: 1,
        wide: None,
        tile_bricks: 2,
        halo: h,
        tiles: Vec::new(),
        estimated_bytes: 0,
        min_quality: None,
        trim: None,
        extractor: Default::default(),
        extractors: Default::default(),
    };
    for i in 0..2000u64 {
        let p = [0, 1, 2].map(|a| (crate::random::Stream::new(3, &[a]).unit(i) - 0.5) as f32);
        let mut seen = Vec::new();
        plan.tiles_near(p, plan.halo, |k| seen.push(k));
        for z in -6..6 {
            for y in -6..6 {
                for x in -6..6 {
                    if plan.in_halo([x, y, z], p) {
                        assert!(seen.contains(&[x, y, z]), "{p:?} {x} {y} {z}");
                    }
                }
            }
        }
    }
}
