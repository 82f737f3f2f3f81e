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
        let mut out = seed;
        for _ in 0..dilate {
            out = out.grown_by_one();
        }
        out
    }

    /// The grid grown by one cell in every direction (each active cell's 3 x 3 x 3
    /// cube), on the bricks' masks: the cube is the product of three one-cell
    /// dilations, along x, y and z, each a few shifts of a brick's eight 64-bit words
    /// and a spill into the neighbour brick. Repeated `d` times it is the cube of
    /// `2 d + 1` cells, the same cells as inserting every cube's cells one by one.
    pub fn grown_by_one(&self) -> Self {
        let bricks = grow(&grow(&grow(&self.bricks, 0, true), 1, true), 2, true);
        BrickGrid {
            origin: self.origin,
            voxel: self.voxel,
            bricks,
        }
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
        // One grid per dilation, grown that many cells, then their union.
        let mut by_dilation: Vec<(i32, BrickGrid)> = Vec::new();
        for (c, d) in seeds {
            let d = d.max(0);
            let at = match by_dilation.iter().position(|(e, _)| *e == d) {
                Some(at) => at,
                None => {
                    by_dilation.push((d, BrickGrid::new(origin, voxel)));
                    by_dilation.len() - 1
                }
            };
            by_dilation[at].1.insert(c);
        }
        let mut out = BrickGrid::new(origin, voxel);
        for (d, mut g) in by_dilation {
            for _ in 0..d {
                g = g.grown_by_one();
            }
            for (b, m) in g.bricks {
                let e = out.bricks.entry(b).or_insert([0; 8]);
                for (w, v) in e.iter_mut().zip(m) {
                    *w |= v;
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

    /// The corners of the active cells, each once, sorted by (z, y, x): the points
    /// where the field is evaluated (shared between neighbouring cells and bricks).
    /// The same list as [`corners_of_cells`] of [`Self::cells`], found on the bricks'
    /// masks: a corner is a lattice point whose cell or one of the seven cells below
    /// it (towards -x, -y, -z) is active, the masks grown by one towards +x, +y and
    /// +z (shifts and a spill into the next brick), then read out in global order.
    /// No sort of the eight corners of every cell, which on the bunny took most of the
    /// grid stage.
    pub fn corners(&self) -> Vec<[i32; 3]> {
        let points = grow(&grow(&grow(&self.bricks, 0, false), 1, false), 2, false);
        // Global (z, y, x) order: brick layers by z, each local z layer through every
        // brick row by y, each local row through the bricks of the row by x.
        let mut keys: Vec<[i32; 3]> = points.keys().copied().collect();
        keys.sort_unstable_by_key(|k| (k[2], k[1], k[0]));
        let total: usize = points
            .values()
            .map(|m| m.iter().map(|w| w.count_ones() as usize).sum::<usize>())
            .sum();
        let mut out = Vec::with_capacity(total);
        let mut slab = 0;
        while slab < keys.len() {
            let bz = keys[slab][2];
            let slab_end = slab + keys[slab..].partition_point(|k| k[2] == bz);
            for lz in 0..8usize {
                let mut row = slab;
                while row < slab_end {
                    let by = keys[row][1];
                    let row_end = row + keys[row..slab_end].partition_point(|k| k[1] == by);
                    for ly in 0..8usize {
                        for b in &keys[row..row_end] {
                            let bits = (points[b][lz] >> (8 * ly)) & 0xFF;
                            for lx in 0..8usize {
                                if bits & (1 << lx) != 0 {
                                    out.push([
                                        b[0] * BRICK + lx as i32,
                                        by * BRICK + ly as i32,
                                        bz * BRICK + lz as i32,
                                    ]);
                                }
                            }
                        }
                    }
                    row = row_end;
                }
            }
            slab = slab_end;
        }
        out
    }

    /// Keeps the bricks whose coordinate passes `keep` (a tile's own bricks).
    pub fn retain_bricks(&mut self, mut keep: impl FnMut(&[i32; 3]) -> bool) {
        self.bricks.retain(|b, _| keep(b));
    }
}

/// Bricks' masks of active cells by brick coordinate.
type Masks = HashMap<[i32; 3], [u64; 8], LatticeBuildHasher>;

/// The masks grown by one cell along `axis`, towards + and, when `both`, towards -:
/// a few shifts of each brick's eight 64-bit words (a word is one z layer, bit
/// x + 8 y) and a spill into the neighbour bricks.
fn grow(from: &Masks, axis: usize, both: bool) -> Masks {
    const X0: u64 = 0x0101_0101_0101_0101;
    const X7: u64 = X0 << 7;
    const Y0: u64 = 0xFF;
    const Y7: u64 = Y0 << 56;
    fn add(out: &mut Masks, b: [i32; 3], m: [u64; 8]) {
        if m.iter().any(|w| *w != 0) {
            let e = out.entry(b).or_insert([0; 8]);
            for (w, v) in e.iter_mut().zip(m) {
                *w |= v;
            }
        }
    }
    let mut out = Masks::with_capacity_and_hasher(from.len() * 2, LatticeBuildHasher::default());
    for (&b, m) in from {
        let (mut own, mut up, mut down) = ([0u64; 8], [0u64; 8], [0u64; 8]);
        for w in 0..8 {
            let v = m[w];
            match axis {
                0 => {
                    own[w] |= v | ((v << 1) & !X0);
                    up[w] |= (v & X7) >> 7;
                    if both {
                        own[w] |= (v >> 1) & !X7;
                        down[w] |= (v & X0) << 7;
                    }
                }
                1 => {
                    own[w] |= v | (v << 8);
                    up[w] |= (v & Y7) >> 56;
                    if both {
                        own[w] |= v >> 8;
                        down[w] |= (v & Y0) << 56;
                    }
                }
                _ => {
                    own[w] |= v;
                    if w < 7 {
                        own[w + 1] |= v;
                    } else {
                        up[0] |= v;
                    }
                    if both {
                        if w > 0 {
                            own[w - 1] |= v;
                        } else {
                            down[7] |= v;
                        }
                    }
                }
            }
        }
        let (mut next, mut prev) = (b, b);
        next[axis] += 1;
        prev[axis] -= 1;
        add(&mut out, b, own);
        add(&mut out, next, up);
        add(&mut out, prev, down);
    }
    out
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
    fn grown_grids_are_the_cubes_of_their_cells() {
        // Cells scattered across brick faces, edges and corners, on both signs.
        let mut seed = BrickGrid::new([0.0; 3], 1.0);
        for i in 0..300i32 {
            seed.insert([(i * 37) % 41 - 20, (i * 11) % 29 - 14, (i * 7) % 23 - 8]);
        }
        seed.insert([7, 7, 7]);
        seed.insert([-8, -1, 15]);
        assert_eq!(seed.corners(), corners_of_cells(&seed.cells()));
        for d in 1..=3 {
            let mut naive = BrickGrid::new([0.0; 3], 1.0);
            for c in seed.cells() {
                for dz in -d..=d {
                    for dy in -d..=d {
                        for dx in -d..=d {
                            naive.insert([c[0] + dx, c[1] + dy, c[2] + dz]);
                        }
                    }
                }
            }
            let mut grown = seed.clone();
            for _ in 0..d {
                grown = grown.grown_by_one();
            }
            assert_eq!(grown.cells(), naive.cells(), "dilation {d}");
            assert_eq!(
                grown.corners(),
                corners_of_cells(&grown.cells()),
                "dilation {d}"
            );
            assert_eq!(grown.num_bricks(), naive.num_bricks(), "dilation {d}");
        }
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
