//! Xrt constants the assembler predefines: the ray-state selectors `rt.getf` and `rt.geti`
//! accept, and the host-service numbers `ecall` takes in a7.

/// Float fields readable with `rt.getf fd, SEL`.
pub const GETF_SELECTORS: &[(&str, i32, &str)] = &[
    ("RT_ORIGIN_X", 0, "ray origin x"),
    ("RT_ORIGIN_Y", 1, "ray origin y"),
    ("RT_ORIGIN_Z", 2, "ray origin z"),
    ("RT_DIR_X", 3, "ray direction x"),
    ("RT_DIR_Y", 4, "ray direction y"),
    ("RT_DIR_Z", 5, "ray direction z"),
    ("RT_TMIN", 6, "ray t_min"),
    ("RT_TMAX", 7, "ray t_max as set by rt.tlim (hits lie below it; boxes cull at the hit, see rt.box)"),
    ("RT_HIT_T", 8, "distance of the current hit"),
    ("RT_HIT_U", 9, "barycentric u of the current hit"),
    ("RT_HIT_V", 10, "barycentric v of the current hit"),
    ("RT_BOX_T0", 11, "entry distance of child 0 from the last rt.box"),
    ("RT_BOX_T1", 12, "entry distance of child 1 from the last rt.box"),
];

/// Integer fields readable with `rt.geti rd, SEL`.
pub const GETI_SELECTORS: &[(&str, i32, &str)] = &[
    ("RT_HIT_PRIM", 0, "primitive id of the current hit, -1 if none"),
    ("RT_RAY_ID", 1, "index of the current ray in the chip's ray storage"),
    ("RT_TREELET", 2, "treelet the current ray was fetched for"),
    ("RT_TAG", 3, "tag the ray was emitted with"),
    ("RT_KIND", 4, "kind the ray was emitted with"),
];

/// Host services: `ecall` with the service number in a7 and arguments in a0..a2.
pub const HOST_SERVICES: &[(&str, i32, &str)] = &[
    ("SYS_PRINT_INT", 1, "print a0 as a signed decimal integer"),
    ("SYS_PRINT_FLOAT", 2, "print fa0 as a float"),
    ("SYS_PRINT_STRING", 4, "print the NUL-terminated string at a0"),
    ("SYS_PRINT_CHAR", 11, "print the character in a0"),
    ("SYS_EXIT", 93, "end this thread with exit status a0 (the run's status is the first non-zero one)"),
    ("SYS_STATS_BEGIN", 1000, "start counting statistics region a0"),
    ("SYS_STATS_END", 1001, "stop counting statistics region a0"),
];

/// Every predefined constant: selectors and host services.
pub fn predefined_constants() -> impl Iterator<Item = (&'static str, i32)> {
    GETF_SELECTORS.iter().chain(GETI_SELECTORS).chain(HOST_SERVICES).map(|(n, v, _)| (*n, *v))
}
