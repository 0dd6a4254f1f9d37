//! A uniform cell grid built by counting sort: memory and time linear in the particle count.

use glam::DVec3;

pub struct CellGrid {
    origin: DVec3,
    cell: f64,
    dims: [i64; 3],
    /// start[c]..start[c+1] index `sorted` for cell c
    start: Vec<u32>,
    sorted: Vec<u32>,
}

impl CellGrid {
    /// Cells of at least `min_cell` over the bounding box of `x`. If the box is sparse (a few
    /// particles far apart), cells grow so the grid never has more than ~4 cells per particle.
    pub fn new(x: &[DVec3], min_cell: f64) -> Self {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        // Non-finite positions (a run blowing up between two health checks) stay out of the box:
        // an infinite extent would never fit the cell budget. They are clamped into edge cells.
        for p in x.iter().filter(|p| p.is_finite()) {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        if !lo.is_finite() {
            lo = DVec3::ZERO;
            hi = DVec3::ZERO;
        }
        let extent = (hi - lo).max(DVec3::splat(0.0));
        let mut cell = min_cell.max(1e-300);
        let budget = (4 * x.len()).max(64) as f64;
        loop {
            let d = (extent / cell).floor() + DVec3::ONE;
            if d.x * d.y * d.z <= budget {
                break;
            }
            cell *= 1.25;
        }
        let d = (extent / cell).floor() + DVec3::ONE;
        let dims = [d.x as i64, d.y as i64, d.z as i64];
        let ncell = (dims[0] * dims[1] * dims[2]) as usize;
        let mut grid = CellGrid {
            origin: lo,
            cell,
            dims,
            start: vec![0; ncell + 1],
            sorted: vec![0; x.len()],
        };
        let keys: Vec<usize> = x.iter().map(|p| grid.key(grid.coords(*p))).collect();
        for &k in &keys {
            grid.start[k + 1] += 1;
        }
        for c in 0..ncell {
            grid.start[c + 1] += grid.start[c];
        }
        let mut fill = grid.start.clone();
        for (i, &k) in keys.iter().enumerate() {
            grid.sorted[fill[k] as usize] = i as u32;
            fill[k] += 1;
        }
        grid
    }

    fn coords(&self, p: DVec3) -> [i64; 3] {
        let c = ((p - self.origin) / self.cell).floor();
        [
            (c.x as i64).clamp(0, self.dims[0] - 1),
            (c.y as i64).clamp(0, self.dims[1] - 1),
            (c.z as i64).clamp(0, self.dims[2] - 1),
        ]
    }

    fn key(&self, c: [i64; 3]) -> usize {
        ((c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]) as usize
    }

    /// Calls `f` with every particle in the 27 cells around `p` (in a fixed order).
    pub fn for_each_near(&self, p: DVec3, mut f: impl FnMut(u32)) {
        let c = self.coords(p);
        for dz in -1..=1 {
            let z = c[2] + dz;
            if z < 0 || z >= self.dims[2] {
                continue;
            }
            for dy in -1..=1 {
                let y = c[1] + dy;
                if y < 0 || y >= self.dims[1] {
                    continue;
                }
                for dx in -1..=1 {
                    let xx = c[0] + dx;
                    if xx < 0 || xx >= self.dims[0] {
                        continue;
                    }
                    let k = self.key([xx, y, z]);
                    for &j in &self.sorted[self.start[k] as usize..self.start[k + 1] as usize] {
                        f(j);
                    }
                }
            }
        }
    }
}
