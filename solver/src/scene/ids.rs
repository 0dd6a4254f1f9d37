//! Index newtypes, so a particle index cannot be passed where a material index is meant.

use serde::{Deserialize, Serialize};

macro_rules! index_type {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
        pub struct $name(pub u32);

        impl $name {
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }
        }
    };
}

index_type!(
    /// A particle: index into the particle columns.
    ParticleId
);
index_type!(
    /// A material: index into the scene's material table.
    MaterialId
);
index_type!(
    /// A wall (plate or cylinder): index into the scene's wall list.
    WallId
);
index_type!(
    /// A bond: index into the bond columns.
    BondId
);
index_type!(
    /// A bond model: index into the scene's bond model table.
    BondModelId
);
