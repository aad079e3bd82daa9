//! Xrt ray-state selectors: the immediates `rt.getf` and `rt.geti` accept.

/// Float fields readable with `rt.getf fd, SEL`.
pub const GETF_SELECTORS: &[(&str, i32, &str)] = &[
    ("RT_ORIGIN_X", 0, "ray origin x"),
    ("RT_ORIGIN_Y", 1, "ray origin y"),
    ("RT_ORIGIN_Z", 2, "ray origin z"),
    ("RT_DIR_X", 3, "ray direction x"),
    ("RT_DIR_Y", 4, "ray direction y"),
    ("RT_DIR_Z", 5, "ray direction z"),
    ("RT_TMIN", 6, "ray t_min"),
    ("RT_TMAX", 7, "ray t_max (shrinks as closer hits are found)"),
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
