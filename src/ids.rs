//! Newtype ids used across module borders.
//!
//! Ids are dense indices (`u32`) into the owning container, not the ids a file gave its grains:
//! [`GrainId`] indexes [`crate::scene::Packing::disks`] and [`ContactId`] indexes
//! [`crate::contact::ContactNetwork::contacts`]. The file's own ids are kept in
//! [`crate::scene::Disk::id`] for messages and output.

use serde::{Deserialize, Serialize};

macro_rules! id_type {
    ($(#[$m:meta])* $name:ident) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
        #[serde(transparent)]
        pub struct $name(pub u32);

        impl $name {
            /// The index as `usize`.
            #[inline]
            pub fn idx(self) -> usize {
                self.0 as usize
            }
        }

        impl From<usize> for $name {
            #[inline]
            fn from(i: usize) -> Self {
                $name(u32::try_from(i).expect("index fits in u32"))
            }
        }
    };
}

id_type!(
    /// A grain: index into the packing's disks.
    GrainId
);
id_type!(
    /// A contact: index into a contact network's contacts.
    ContactId
);
