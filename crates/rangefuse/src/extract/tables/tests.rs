//! Tests of `tables.rs`, in their own file so that the source stays short and reads top to bottom.

use super::*;
use std::collections::HashMap;

/// Corners of the face normal to `axis` at `side` (0 or 1), counter-clockwise seen
/// from outside the cell.
fn face_corners(axis: usize, side: i32) -> [usize; 4] {
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    // (u, v, axis) is right-handed: this order is counter-clockwise around +axis.
    let mut uv = [(0, 0), (1, 0), (1, 1), (0, 1)];
    if side == 0 {
        uv.reverse();
    }
    uv.map(|(a, b)| {
        (0..8)
            .find(|&c| {
                let o = CORNER_OFFSETS[c];
                o[axis] == side && o[u] == a && o[v] == b
            })
            .unwrap()
    })
}

fn edge_of(a: usize, b: usize) -> usize {
    EDGE_CORNERS
        .iter()
        .position(|&e| e == [a, b] || e == [b, a])
        .unwrap()
}

/// The faces (axis, side) that contain edge `e`.
fn edge_faces(e: usize) -> Vec<(usize, i32)> {
    let [a, b] = EDGE_CORNERS[e];
    let (oa, ob) = (CORNER_OFFSETS[a], CORNER_OFFSETS[b]);
    (0..3)
        .filter(|&k| oa[k] == ob[k])
        .map(|k| (k, oa[k]))
        .collect()
}

fn share_face(e1: usize, e2: usize) -> bool {
    let f2 = edge_faces(e2);
    edge_faces(e1).iter().any(|f| f2.contains(f))
}

fn midpoint(e: usize) -> [f64; 3] {
    let [a, b] = EDGE_CORNERS[e];
    [0, 1, 2].map(|k| 0.5 * f64::from(CORNER_OFFSETS[a][k] + CORNER_OFFSETS[b][k]))
}

fn dist(p: [f64; 3], q: [f64; 3]) -> f64 {
    (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt()
}

/// Step 3 of the module docs: minimum total diagonal length triangulation of one loop
/// (edge numbers in loop order), without diagonals inside a face.
fn triangulate(lp: &[usize], out: &mut Vec<[usize; 3]>) {
    let m = lp.len();
    let weight = |i: usize, j: usize| {
        if j == i + 1 || (i == 0 && j == m - 1) {
            0.0
        } else if share_face(lp[i], lp[j]) {
            f64::INFINITY
        } else {
            dist(midpoint(lp[i]), midpoint(lp[j]))
        }
    };
    let mut best = vec![vec![0.0f64; m]; m];
    let mut split = vec![vec![0usize; m]; m];
    for len in 2..m {
        for i in 0..m - len {
            let j = i + len;
            best[i][j] = f64::INFINITY;
            for k in i + 1..j {
                let c = best[i][k] + best[k][j] + weight(i, k) + weight(k, j);
                if c < best[i][j] {
                    best[i][j] = c;
                    split[i][j] = k;
                }
            }
        }
    }
    assert!(
        best[0][m - 1].is_finite(),
        "no valid triangulation of {lp:?}"
    );
    let mut stack = vec![(0, m - 1)];
    while let Some((i, j)) = stack.pop() {
        if j > i + 1 {
            let k = split[i][j];
            out.push([lp[i], lp[k], lp[j]]);
            stack.push((k, j));
            stack.push((i, k));
        }
    }
}

/// Steps 1 to 3 of the module docs for one case.
fn generate_case(case: usize) -> Vec<[usize; 3]> {
    let inside = |c: usize| case & (1 << c) != 0;
    let mut next = [usize::MAX; 12];
    for axis in 0..3 {
        for side in 0..2 {
            let f = face_corners(axis, side);
            for k in 0..4 {
                if inside(f[k]) && !inside(f[(k + 1) % 4]) {
                    // The walk leaves a run of inside corners at f[k]: find its start.
                    let exit = edge_of(f[k], f[(k + 1) % 4]);
                    let mut j = k;
                    while inside(f[(j + 3) % 4]) {
                        j = (j + 3) % 4;
                    }
                    let entry = edge_of(f[(j + 3) % 4], f[j]);
                    assert_eq!(next[entry], usize::MAX, "edge {entry} starts twice");
                    next[entry] = exit;
                }
            }
        }
    }
    let mut seen = [false; 12];
    let mut tris = Vec::new();
    for e in 0..12 {
        if next[e] == usize::MAX || seen[e] {
            continue;
        }
        let mut lp = Vec::new();
        let mut x = e;
        while !seen[x] {
            seen[x] = true;
            lp.push(x);
            x = next[x];
        }
        assert_eq!(x, e, "segments of case {case} do not close");
        triangulate(&lp, &mut tris);
    }
    tris
}

fn generate() -> Vec<[i8; 16]> {
    (0..256)
        .map(|case| {
            let tris = generate_case(case);
            assert!(tris.len() <= 5);
            let mut row = [-1i8; 16];
            for (i, &e) in tris.iter().flatten().enumerate() {
                row[i] = e as i8;
            }
            row
        })
        .collect()
}

fn triangles(case: usize) -> Vec<[usize; 3]> {
    let row = TRI_TABLE[case];
    let n = row.iter().position(|&e| e < 0).unwrap();
    assert_eq!(n % 3, 0);
    assert!(row[n..].iter().all(|&e| e == -1));
    row[..n]
        .chunks(3)
        .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
        .collect()
}

/// Directed edges of a case's triangles that no other triangle of the cell uses: the
/// boundary of the cell's surface.
fn boundary(case: usize) -> Vec<[usize; 2]> {
    let mut count: HashMap<[usize; 2], usize> = HashMap::new();
    for t in triangles(case) {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry([a.min(b), a.max(b)]).or_default() += 1;
        }
    }
    let mut out = Vec::new();
    for t in triangles(case) {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if count[&[a.min(b), a.max(b)]] == 1 {
                out.push([a, b]);
            }
        }
    }
    out
}

#[test]
fn triangle_table_is_the_documented_procedure() {
    let generated = generate();
    for case in 0..256 {
        assert_eq!(TRI_TABLE[case], generated[case], "case {case:#04x}");
    }
}

/// Prints the table in source form: `cargo test -p rangefuse --lib
/// print_triangle_table -- --ignored --nocapture`.
#[test]
#[ignore]
fn print_triangle_table() {
    for (case, row) in generate().iter().enumerate() {
        let row: Vec<String> = row.iter().map(|e| e.to_string()).collect();
        println!("    [{}], // {case:#04x}", row.join(", "));
    }
}

#[test]
fn edge_table_marks_sign_changes() {
    for case in 0..256usize {
        for (e, &[a, b]) in EDGE_CORNERS.iter().enumerate() {
            let crossed = (case >> a & 1) != (case >> b & 1);
            assert_eq!(
                EDGE_TABLE[case] >> e & 1 == 1,
                crossed,
                "case {case} edge {e}"
            );
        }
    }
    // Spot checks against the classical table.
    assert_eq!(EDGE_TABLE[1], 0x109);
    assert_eq!(EDGE_TABLE[0x80], 0x8c0);
    assert_eq!(EDGE_TABLE[0xff], 0);
}

#[test]
fn edges_join_neighbouring_corners() {
    for [a, b] in EDGE_CORNERS {
        let d: i32 = (0..3)
            .map(|k| (CORNER_OFFSETS[a][k] - CORNER_OFFSETS[b][k]).abs())
            .sum();
        assert_eq!(d, 1);
    }
}

#[test]
fn triangles_use_exactly_the_crossed_edges() {
    for case in 0..256 {
        let mut used = 0u16;
        for t in triangles(case) {
            assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2], "case {case}");
            for e in t {
                assert!(EDGE_TABLE[case] >> e & 1 == 1, "case {case} edge {e}");
                used |= 1 << e;
            }
        }
        assert_eq!(used, EDGE_TABLE[case], "case {case}");
    }
}

/// Within a cell: no edge in more than two triangles nor twice in one direction; edges
/// used once lie on a face (they are the cuts the neighbour must match); edges used
/// twice cross the interior (so no neighbour can use them too).
#[test]
fn cell_surfaces_are_oriented_with_their_boundary_on_faces() {
    for case in 0..256 {
        let mut undirected: HashMap<[usize; 2], usize> = HashMap::new();
        let mut directed: HashMap<[usize; 2], usize> = HashMap::new();
        for t in triangles(case) {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *undirected.entry([a.min(b), a.max(b)]).or_default() += 1;
                *directed.entry([a, b]).or_default() += 1;
            }
        }
        assert!(directed.values().all(|&n| n == 1), "case {case}");
        for (&[a, b], &n) in &undirected {
            match n {
                1 => assert!(share_face(a, b), "case {case}: cut {a}-{b} off the faces"),
                2 => assert!(!share_face(a, b), "case {case}: diagonal {a}-{b} in a face"),
                _ => panic!("case {case}: edge {a}-{b} in {n} triangles"),
            }
        }
    }
}

/// For two cells sharing a face, the cuts of the lower cell on its upper face must be
/// the cuts of the upper cell on its lower face, in the opposite direction, for every
/// pair of cases that agree on the four shared corners.
#[test]
fn neighbouring_cells_cut_their_shared_face_identically() {
    // Corner of the upper cell that coincides with corner `c` of the lower cell.
    let shifted = |c: usize, axis: usize| {
        let mut o = CORNER_OFFSETS[c];
        o[axis] -= 1;
        CORNER_OFFSETS.iter().position(|&p| p == o).unwrap()
    };
    let mut pairs = 0;
    for axis in 0..3 {
        let upper_face: Vec<usize> = (0..8).filter(|&c| CORNER_OFFSETS[c][axis] == 1).collect();
        for a in 0..256usize {
            for b in 0..256usize {
                if upper_face
                    .iter()
                    .any(|&c| (a >> c & 1) != (b >> shifted(c, axis) & 1))
                {
                    continue;
                }
                pairs += 1;
                let map_edge = |e: usize| {
                    let [p, q] = EDGE_CORNERS[e];
                    edge_of(shifted(p, axis), shifted(q, axis))
                };
                let on = |e: usize, side: i32| edge_faces(e).contains(&(axis, side));
                let mut cuts_a: Vec<[usize; 2]> = boundary(a)
                    .into_iter()
                    .filter(|&[p, q]| on(p, 1) && on(q, 1))
                    .map(|[p, q]| [map_edge(q), map_edge(p)])
                    .collect();
                let mut cuts_b: Vec<[usize; 2]> = boundary(b)
                    .into_iter()
                    .filter(|&[p, q]| on(p, 0) && on(q, 0))
                    .collect();
                cuts_a.sort_unstable();
                cuts_b.sort_unstable();
                assert_eq!(cuts_a, cuts_b, "axis {axis}, cases {a:#04x} / {b:#04x}");
            }
        }
    }
    assert_eq!(pairs, 3 * 256 * 16);
}

/// A lone inside corner is cut off by one triangle facing away from it, and a lone
/// outside corner by one triangle facing toward it.
#[test]
fn single_corner_cases_face_the_outside() {
    for c in 0..8 {
        for (case, away) in [(1usize << c, 1.0), (255 ^ (1usize << c), -1.0)] {
            let t = triangles(case);
            assert_eq!(t.len(), 1);
            let [p, q, r] = t[0].map(midpoint);
            let u = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
            let v = [r[0] - p[0], r[1] - p[1], r[2] - p[2]];
            let n = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            let o = CORNER_OFFSETS[c].map(f64::from);
            let d: f64 = (0..3).map(|k| n[k] * (p[k] - o[k])).sum();
            assert!(d * away > 0.0, "case {case:#04x}");
        }
    }
}
