//! Normals from the raster of a range map: the cross product of the central
//! differences along the row and the column.

use crate::linalg::{cross, sub_widened, unit_f32};
use crate::parallel;
use crate::scan::Grid;

/// `#P by 3` unit normals from the grid; `[0, 0, 0]` for samples without a usable
/// neighbour along both directions. A neighbour farther than `max_step` times the
/// median grid step is treated as missing (a depth jump across a silhouette).
///
/// The sign follows the raster's handedness (`d/dcol x d/drow`, rows going down), the
/// same for every sample; orient toward the scanner afterwards.
pub fn grid_normals(points: &[[f32; 3]], grid: &Grid, max_step: f32) -> Vec<[f32; 3]> {
    let step = median_step(points, grid);
    let limit2 = (max_step as f64 * step).powi(2);
    let w = grid.width;
    let mut out = vec![[0.0f32; 3]; points.len()];
    let per_row: Vec<Vec<(u32, [f32; 3])>> = parallel::map_indexed(grid.height, |r| {
        let mut row_out = Vec::new();
        for c in 0..w {
            let Some(i) = grid.at(c as isize, r as isize) else {
                continue;
            };
            let p = points[i as usize];
            let near = |dc: isize, dr: isize| {
                grid.at(c as isize + dc, r as isize + dr)
                    .map(|j| points[j as usize])
                    .filter(|q| {
                        let d = sub_widened(*q, p);
                        d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= limit2
                    })
            };
            let diff = |a: Option<[f32; 3]>, b: Option<[f32; 3]>| match (a, b) {
                (Some(a), Some(b)) => Some(sub_widened(a, b)),
                (Some(a), None) => Some(sub_widened(a, p)),
                (None, Some(b)) => Some(sub_widened(p, b)),
                (None, None) => None,
            };
            let (Some(du), Some(dv)) =
                (diff(near(1, 0), near(-1, 0)), diff(near(0, 1), near(0, -1)))
            else {
                continue;
            };
            // Rows go down the raster: dv points down, so -dv is "up".
            if let Some(n) = unit_f32(cross(du, [-dv[0], -dv[1], -dv[2]])) {
                row_out.push((i, n));
            }
        }
        row_out
    });
    for row in per_row {
        for (i, n) in row {
            out[i as usize] = n;
        }
    }
    out
}

/// Median distance between horizontally adjacent valid cells (world units); 1 when the
/// grid has no adjacent pair.
fn median_step(points: &[[f32; 3]], grid: &Grid) -> f64 {
    let mut d = Vec::new();
    for r in 0..grid.height as isize {
        for c in 0..grid.width as isize - 1 {
            if let (Some(a), Some(b)) = (grid.at(c, r), grid.at(c + 1, r)) {
                let v = sub_widened(points[a as usize], points[b as usize]);
                d.push(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            }
        }
    }
    if d.is_empty() {
        return 1.0;
    }
    let mid = d.len() / 2;
    d.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    d[mid].sqrt().max(1e-12)
}
