//! Xrt constants the assembler predefines: the ray-state selectors `rt.getf` and `rt.geti`
//! accept, and the host-service numbers `ecall` takes in a7, each an enum the emulator matches
//! exhaustively and a table the assembler and the ISA reference read.

/// An enum of numbered Xrt constants, with the table the assembler and the ISA reference read
/// (name, number, meaning): one row per variant, so that the emulator's exhaustive matches and
/// the documentation come from the same list.
macro_rules! numbered {
    ($(#[$m:meta])* $name:ident, $table:ident: $( $variant:ident = $num:literal, $text:literal, $doc:literal; )*) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $name {
            $( #[doc = $doc] $variant = $num, )*
        }

        impl $name {
            /// Every variant, in table order.
            pub const ALL: &[$name] = &[$($name::$variant),*];

            /// The variant with this number, if any.
            pub fn from_number(n: i64) -> Option<$name> {
                match n {
                    $( $num => Some($name::$variant), )*
                    _ => None,
                }
            }

            /// The assembler's predefined name for it.
            pub fn constant(self) -> &'static str {
                match self {
                    $( $name::$variant => $text, )*
                }
            }

            /// What it means.
            pub fn description(self) -> &'static str {
                match self {
                    $( $name::$variant => $doc, )*
                }
            }
        }

        /// (name, number, meaning), in table order.
        pub const $table: &[(&str, i32, &str)] = &[ $( ($text, $num, $doc), )* ];
    };
}

numbered! {
    /// Float fields readable with `rt.getf fd, SEL`.
    GetfSelector, GETF_SELECTORS:
    OriginX = 0, "RT_ORIGIN_X", "ray origin x";
    OriginY = 1, "RT_ORIGIN_Y", "ray origin y";
    OriginZ = 2, "RT_ORIGIN_Z", "ray origin z";
    DirX = 3, "RT_DIR_X", "ray direction x";
    DirY = 4, "RT_DIR_Y", "ray direction y";
    DirZ = 5, "RT_DIR_Z", "ray direction z";
    Tmin = 6, "RT_TMIN", "ray t_min";
    Tmax = 7, "RT_TMAX", "ray t_max as set by rt.tlim (hits lie below it; boxes cull at the hit, see rt.box)";
    HitT = 8, "RT_HIT_T", "distance of the current hit";
    HitU = 9, "RT_HIT_U", "barycentric u of the current hit";
    HitV = 10, "RT_HIT_V", "barycentric v of the current hit";
    BoxT0 = 11, "RT_BOX_T0", "entry distance of child 0 from the last rt.box";
    BoxT1 = 12, "RT_BOX_T1", "entry distance of child 1 from the last rt.box";
}

numbered! {
    /// Integer fields readable with `rt.geti rd, SEL`.
    GetiSelector, GETI_SELECTORS:
    HitPrim = 0, "RT_HIT_PRIM", "primitive id of the current hit, -1 if none";
    RayId = 1, "RT_RAY_ID", "index of the current ray in the chip's ray storage";
    Treelet = 2, "RT_TREELET", "treelet the current ray was fetched for";
    Tag = 3, "RT_TAG", "tag the ray was emitted with";
    Kind = 4, "RT_KIND", "kind the ray was emitted with";
}

numbered! {
    /// Host services: `ecall` with the service number in a7 and arguments in a0..a2.
    HostService, HOST_SERVICES:
    PrintInt = 1, "SYS_PRINT_INT", "print a0 as a signed decimal integer";
    PrintFloat = 2, "SYS_PRINT_FLOAT", "print fa0 as a float";
    PrintString = 4, "SYS_PRINT_STRING", "print the NUL-terminated string at a0";
    PrintChar = 11, "SYS_PRINT_CHAR", "print the character in a0";
    Exit = 93, "SYS_EXIT", "end this thread with exit status a0 (the run's status is the first non-zero one)";
    StatsBegin = 1000, "SYS_STATS_BEGIN", "start counting statistics region a0";
    StatsEnd = 1001, "SYS_STATS_END", "stop counting statistics region a0";
}

/// Every predefined constant: selectors and host services.
pub fn predefined_constants() -> impl Iterator<Item = (&'static str, i32)> {
    GETF_SELECTORS.iter().chain(GETI_SELECTORS).chain(HOST_SERVICES).map(|(n, v, _)| (*n, *v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_enum_and_its_table_agree_row_for_row() {
        fn check<T: Copy + PartialEq + std::fmt::Debug>(
            all: &[T],
            table: &[(&str, i32, &str)],
            from: impl Fn(i64) -> Option<T>,
            name: impl Fn(T) -> &'static str,
        ) {
            assert_eq!(all.len(), table.len());
            for (&v, &(n, num, _)) in all.iter().zip(table) {
                assert_eq!(from(i64::from(num)), Some(v));
                assert_eq!(name(v), n);
            }
            let numbers: std::collections::BTreeSet<i32> = table.iter().map(|r| r.1).collect();
            assert_eq!(numbers.len(), table.len(), "numbers are unique");
            assert_eq!(from(-1), None);
        }
        check(GetfSelector::ALL, GETF_SELECTORS, GetfSelector::from_number, GetfSelector::constant);
        check(GetiSelector::ALL, GETI_SELECTORS, GetiSelector::from_number, GetiSelector::constant);
        check(HostService::ALL, HOST_SERVICES, HostService::from_number, HostService::constant);
    }
}
