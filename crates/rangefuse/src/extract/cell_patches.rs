//! The surface patches of each of the 256 Marching Cubes cases, derived once from the
//! triangle table: which loops of cube edges Extended Marching Cubes may replace by a
//! fan. Table-derived data, kept apart from the cell passes of [`super::emc`].

use std::collections::HashMap;
use std::sync::OnceLock;

use super::tables::TRI_TABLE;

/// One patch of a cell's surface: the loop of cube edges around it, in the
/// triangles' orientation.
#[derive(Debug, Clone)]
pub(super) struct Patch {
    /// Cube edges (0..12) around the patch; empty for a patch that cannot be fanned.
    pub(super) ring: Vec<u8>,
}

/// The patches of every case, from the triangle table: its triangles grouped by shared
/// edges, each group's boundary chained into a loop.
pub(super) fn case_patches() -> &'static [Vec<Patch>; 256] {
    static TABLE: OnceLock<[Vec<Patch>; 256]> = OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(patches_of_case))
}

fn patches_of_case(case: usize) -> Vec<Patch> {
    let tris: Vec<[u8; 3]> = TRI_TABLE[case]
        .chunks_exact(3)
        .take_while(|t| t[0] >= 0)
        .map(|t| [t[0] as u8, t[1] as u8, t[2] as u8])
        .collect();
    // Group triangles that share an edge (union-find over a handful of triangles).
    let mut group: Vec<usize> = (0..tris.len()).collect();
    fn root(g: &mut [usize], mut i: usize) -> usize {
        while g[i] != i {
            i = g[i];
        }
        i
    }
    for i in 0..tris.len() {
        for j in i + 1..tris.len() {
            let shared = tris[i].iter().filter(|e| tris[j].contains(e)).count();
            if shared >= 2 {
                let (a, b) = (root(&mut group, i), root(&mut group, j));
                group[a] = b;
            }
        }
    }
    let mut roots: Vec<usize> = (0..tris.len()).map(|i| root(&mut group, i)).collect();
    let members = roots.clone();
    roots.sort_unstable();
    roots.dedup();
    let mut out = Vec::new();
    for r in roots {
        let mine: Vec<[u8; 3]> = (0..tris.len())
            .filter(|&i| members[i] == r)
            .map(|i| tris[i])
            .collect();
        // Directed edges whose reverse is not in the group: the boundary.
        let mut next: HashMap<u8, u8> = HashMap::new();
        let mut ok = true;
        for t in &mine {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let reversed = mine
                    .iter()
                    .any(|u| (0..3).any(|m| u[m] == b && u[(m + 1) % 3] == a));
                if !reversed && next.insert(a, b).is_some() {
                    ok = false;
                }
            }
        }
        let Some(&start) = next.keys().min() else {
            continue;
        };
        let mut ring = vec![start];
        let mut x = next[&start];
        while x != start && ring.len() <= 12 {
            ring.push(x);
            x = match next.get(&x) {
                Some(&y) => y,
                None => {
                    ok = false;
                    break;
                }
            };
        }
        // A patch is a disk: one boundary loop through all its boundary edges.
        if ok && ring.len() == next.len() {
            out.push(Patch { ring });
        } else {
            // Never used as a fan: keep it as a non-fannable patch (an empty ring).
            out.push(Patch { ring: Vec::new() });
        }
    }
    out
}
