//! The sparse grid of cells near the samples (docs/design.md section 7): fixed-size bricks
//! of 8^3 cells in a hash keyed by brick coordinate, each a 512-bit mask of its active
//! cells. Only cells within a few cells of a sample are active, so the work and memory
//! follow the surface area, not the volume.

use std::collections::HashMap;

use super::lattice_hash::LatticeBuildHasher;

/// Cells per brick along each axis.
pub const BRICK: i32 = 8;

/// Active cells of a lattice with corner `ijk` at `origin + voxel * ijk`; cell `ijk`
/// spans corners `ijk` to `ijk + 1`.
#[derive(Debug, Clone)]
pub struct BrickGrid {
    /// World position (scan set frame) of lattice point (0, 0, 0).
    pub origin: [f64; 3],
    /// Cell edge length, world units.
    pub voxel: f64,
    bricks: HashMap<[i32; 3], [u64; 8], LatticeBuildHasher>,
}

fn split(c: [i32; 3]) -> ([i32; 3], usize) {
    let b = c.map(|v| v.div_euclid(BRICK));
    let l = c.map(|v| v.rem_euclid(BRICK) as usize);
    (b, l[0] + 8 * (l[1] + 8 * l[2]))
}

impl BrickGrid {
    /// An empty grid.
    pub fn new(origin: [f64; 3], voxel: f64) -> Self {
        BrickGrid {
            origin,
            voxel,
            bricks: HashMap::default(),
        }
    }

    /// The cell holding world point `p`.
    pub fn cell_of(&self, p: [f64; 3]) -> [i32; 3] {
        [0, 1, 2].map(|a| ((p[a] - self.origin[a]) / self.voxel).floor() as i32)
    }

    /// Activates a cell.
    pub fn insert(&mut self, c: [i32; 3]) {
        let (b, bit) = split(c);
        self.bricks.entry(b).or_insert([0; 8])[bit / 64] |= 1 << (bit % 64);
    }

    /// True when the cell is active.
    pub fn contains(&self, c: [i32; 3]) -> bool {
        let (b, bit) = split(c);
        self.bricks
            .get(&b)
            .is_some_and(|m| m[bit / 64] & (1 << (bit % 64)) != 0)
    }

    /// The cells holding a sample of `points` (`#P by 3`), grown by `dilate` cells in
    /// every direction (a cube of `2 dilate + 1` cells around each).
    pub fn around_points(points: &[[f32; 3]], origin: [f64; 3], voxel: f64, dilate: i32) -> Self {
        let mut seed = BrickGrid::new(origin, voxel);
        for p in points {
            seed.insert(seed.cell_of(p.map(f64::from)));
        }
        if dilate <= 0 {
            return seed;
        }
        let mut out = BrickGrid::new(origin, voxel);
        for c in seed.cells() {
            for dz in -dilate..=dilate {
                for dy in -dilate..=dilate {
                    for dx in -dilate..=dilate {
                        out.insert([c[0] + dx, c[1] + dy, c[2] + dz]);
                    }
                }
            }
        }
        out
    }

    /// Like [`Self::around_points`], with a dilation per point (`dilate[i]` cells
    /// around point `i`): wider where the surface may lie farther from the samples
    /// (between misaligned sheets, whose samples have wider supports).
    pub fn around_points_dilated(
        points: &[[f32; 3]],
        origin: [f64; 3],
        voxel: f64,
        dilate: &[i32],
    ) -> Self {
        assert_eq!(points.len(), dilate.len(), "one dilation per point");
        let probe = BrickGrid::new(origin, voxel);
        let mut seeds: HashMap<[i32; 3], i32, LatticeBuildHasher> = HashMap::default();
        for (p, &d) in points.iter().zip(dilate) {
            let e = seeds.entry(probe.cell_of(p.map(f64::from))).or_insert(0);
            *e = (*e).max(d);
        }
        let mut seeds: Vec<([i32; 3], i32)> = seeds.into_iter().collect();
        seeds.sort_unstable();
        let mut out = BrickGrid::new(origin, voxel);
        for (c, d) in seeds {
            let d = d.max(0);
            for dz in -d..=d {
                for dy in -d..=d {
                    for dx in -d..=d {
                        out.insert([c[0] + dx, c[1] + dy, c[2] + dz]);
                    }
                }
            }
        }
        out
    }

    /// Number of bricks holding an active cell.
    pub fn num_bricks(&self) -> usize {
        self.bricks.len()
    }

    /// Number of active cells.
    pub fn num_cells(&self) -> usize {
        self.bricks
            .values()
            .map(|m| m.iter().map(|w| w.count_ones() as usize).sum::<usize>())
            .sum()
    }

    /// Active cells, sorted (z, then y, then x of the brick, then within the brick).
    pub fn cells(&self) -> Vec<[i32; 3]> {
        let mut keys: Vec<[i32; 3]> = self.bricks.keys().copied().collect();
        keys.sort_by_key(|k| (k[2], k[1], k[0]));
        let mut out = Vec::with_capacity(self.num_cells());
        for b in keys {
            let m = &self.bricks[&b];
            for bit in 0..512usize {
                if m[bit / 64] & (1 << (bit % 64)) != 0 {
                    let l = [bit % 8, (bit / 8) % 8, bit / 64];
                    out.push([0, 1, 2].map(|a| b[a] * BRICK + l[a] as i32));
                }
            }
        }
        out
    }

    /// The corners of the active cells, each once, sorted: the points where the field
    /// is evaluated (shared between neighbouring cells and bricks).
    pub fn corners(&self) -> Vec<[i32; 3]> {
        corners_of_cells(&self.cells())
    }

    /// Keeps the bricks whose coordinate passes `keep` (a tile's own bricks).
    pub fn retain_bricks(&mut self, mut keep: impl FnMut(&[i32; 3]) -> bool) {
        self.bricks.retain(|b, _| keep(b));
    }
}

/// The corners of `cells` (`#C by 3`), each once, sorted by (z, y, x).
pub fn corners_of_cells(cells: &[[i32; 3]]) -> Vec<[i32; 3]> {
    if cells.is_empty() {
        return Vec::new();
    }
    // Sorted as one integer key per corner, in parallel: the corners packed
    // (z, y, x) into 64 bits above the smallest coordinate of each axis, which keeps
    // their (z, y, x) order.
    let lo = [0, 1, 2].map(|a| cells.iter().map(|c| c[a]).min().unwrap_or(0));
    let hi = [0, 1, 2].map(|a| i64::from(cells.iter().map(|c| c[a]).max().unwrap_or(0)) + 1);
    let bits = |a: usize| 64 - ((hi[a] - i64::from(lo[a])) as u64).leading_zeros();
    let (bx, by) = (bits(0), bits(1));
    if bx + by + bits(2) > 64 {
        return corners_by_tuple(cells);
    }
    let mut keys: Vec<u64> = Vec::with_capacity(cells.len() * 8);
    for cell in cells {
        let base = [0, 1, 2].map(|a| (i64::from(cell[a]) - i64::from(lo[a])) as u64);
        for k in 0..8u64 {
            let x = base[0] + (k & 1);
            let y = base[1] + ((k >> 1) & 1);
            let z = base[2] + ((k >> 2) & 1);
            keys.push((z << (bx + by)) | (y << bx) | x);
        }
    }
    crate::parallel::sort_unstable(&mut keys);
    keys.dedup();
    let (mx, my) = ((1u64 << bx) - 1, (1u64 << by) - 1);
    keys.into_iter()
        .map(|k| {
            [
                ((k & mx) as i64 + i64::from(lo[0])) as i32,
                (((k >> bx) & my) as i64 + i64::from(lo[1])) as i32,
                ((k >> (bx + by)) as i64 + i64::from(lo[2])) as i32,
            ]
        })
        .collect()
}

/// [`corners_of_cells`] by sorting the coordinates themselves (lattices too wide for
/// one 64-bit key).
fn corners_by_tuple(cells: &[[i32; 3]]) -> Vec<[i32; 3]> {
    let mut c: Vec<[i32; 3]> = Vec::with_capacity(cells.len() * 2);
    for cell in cells {
        for k in 0..8 {
            c.push([
                cell[0] + (k & 1),
                cell[1] + ((k >> 1) & 1),
                cell[2] + ((k >> 2) & 1),
            ]);
        }
    }
    c.sort_unstable_by_key(|k| (k[2], k[1], k[0]));
    c.dedup();
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed_and_tuple_corners_agree() {
        let cells: Vec<[i32; 3]> = (0..500)
            .map(|i: i32| [(i * 37) % 23 - 5, (i * 11) % 17 - 9, (i * 7) % 13])
            .collect();
        assert_eq!(corners_of_cells(&cells), corners_by_tuple(&cells));
        let wide = [[-2_000_000_000, 0, 5], [2_000_000_000, 3, -1_000_000_000]];
        assert_eq!(corners_of_cells(&wide), corners_by_tuple(&wide));
    }

    #[test]
    fn bricks_cells_and_shared_corners() {
        let mut g = BrickGrid::new([0.0; 3], 1.0);
        g.insert([0, 0, 0]);
        g.insert([-1, 0, 0]);
        g.insert([7, 7, 7]);
        g.insert([8, 7, 7]);
        assert_eq!(g.num_bricks(), 3);
        assert_eq!(g.num_cells(), 4);
        assert!(g.contains([-1, 0, 0]) && !g.contains([1, 0, 0]));
        // Two pairs of face neighbours, one pair across bricks: 12 corners each pair.
        assert_eq!(g.corners().len(), 24);
        let around = BrickGrid::around_points(&[[0.5, 0.5, 0.5]], [0.0; 3], 1.0, 1);
        assert_eq!(around.num_cells(), 27);
        assert_eq!(around.corners().len(), 64);
        assert_eq!(around.cell_of([-0.2, 0.0, 3.9]), [-1, 0, 3]);
    }

    #[test]
    fn per_point_dilation_takes_the_widest_in_a_cell() {
        let pts = [[0.5f32, 0.5, 0.5], [0.6, 0.5, 0.5], [10.5, 0.5, 0.5]];
        let g = BrickGrid::around_points_dilated(&pts, [0.0; 3], 1.0, &[1, 2, 0]);
        assert_eq!(g.num_cells(), 125 + 1);
        assert!(g.contains([-2, 2, -2]) && g.contains([10, 0, 0]) && !g.contains([11, 0, 0]));
        let same = BrickGrid::around_points_dilated(&pts, [0.0; 3], 1.0, &[1, 1, 1]);
        let plain = BrickGrid::around_points(&pts, [0.0; 3], 1.0, 1);
        assert_eq!(same.cells(), plain.cells());
    }
}
