//! The levels of one prefix scan (shaders/pass/scan.wgsl) over an array of fixed length: each
//! level's block totals live in one scratch buffer, at offsets the device's binding alignment
//! allows.

use super::shader::SCAN_BLOCK;

/// One level: `count` elements at element `offset` of the scratch buffer (level 0 is the target
/// array itself, offset 0), and its block totals at level + 1.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    pub offset: u64,
    pub count: u64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ScanPlan {
    /// levels[0] describes the target; levels[k ≥ 1] the scratch regions. The last level holds a
    /// single total.
    pub levels: Vec<Level>,
    /// Scratch elements needed.
    pub scratch: u64,
}

impl ScanPlan {
    /// Plan for `count` elements; `align` is the binding offset alignment in elements.
    pub fn new(count: u64, align: u64) -> ScanPlan {
        let block = SCAN_BLOCK as u64;
        let mut levels = vec![Level { offset: 0, count }];
        let mut scratch = 0u64;
        loop {
            let n = levels.last().unwrap().count;
            let sums = n.div_ceil(block).max(1);
            levels.push(Level {
                offset: scratch,
                count: sums,
            });
            scratch = (scratch + sums).next_multiple_of(align);
            if n <= block {
                break;
            }
        }
        ScanPlan { levels, scratch }
    }

    /// Levels that `scan_blocks` runs on: all but the last (which only receives a total).
    pub fn scanned(&self) -> usize {
        self.levels.len() - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_shrink_by_the_block_size_to_one_total() {
        let b = SCAN_BLOCK as u64;
        let p = ScanPlan::new(b * b + 1, 64);
        let counts: Vec<u64> = p.levels.iter().map(|l| l.count).collect();
        assert_eq!(counts, vec![b * b + 1, b + 1, 2, 1]);
        assert_eq!(p.scanned(), 3);
        assert!(p
            .levels
            .windows(2)
            .skip(1)
            .all(|w| w[1].offset >= w[0].offset + w[0].count));
        let small = ScanPlan::new(5, 64);
        assert_eq!(
            small.levels.iter().map(|l| l.count).collect::<Vec<_>>(),
            vec![5, 1]
        );
    }
}
