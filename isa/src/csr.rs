//! Control and status registers: numbers and names, including Xrt's thread-identity CSRs.

/// One CSR: its number, assembly name and a line of documentation.
#[derive(Debug)]
pub struct CsrSpec {
    pub number: u16,
    pub name: &'static str,
    pub doc: &'static str,
}

macro_rules! csrs {
    ($($const:ident = $num:literal, $name:literal, $doc:literal;)*) => {
        $( #[doc = $doc] pub const $const: u16 = $num; )*
        /// Every named CSR.
        pub static CSRS: &[CsrSpec] = &[ $( CsrSpec { number: $num, name: $name, doc: $doc } ),* ];
    };
}

csrs! {
    FFLAGS = 0x001, "fflags", "FP accrued exceptions (NV DZ OF UF NX)";
    FRM = 0x002, "frm", "FP dynamic rounding mode";
    FCSR = 0x003, "fcsr", "frm and fflags together";
    CYCLE = 0xC00, "cycle", "cycle counter, low 32 bits (read-only)";
    TIME = 0xC01, "time", "timer, low 32 bits (read-only)";
    INSTRET = 0xC02, "instret", "instructions retired, low 32 bits (read-only)";
    CYCLEH = 0xC80, "cycleh", "cycle counter, high 32 bits";
    TIMEH = 0xC81, "timeh", "timer, high 32 bits";
    INSTRETH = 0xC82, "instreth", "instructions retired, high 32 bits";
    RT_TID = 0xCC0, "rt.tid", "Xrt: global thread id (0 .. rt.nthreads-1)";
    RT_TP = 0xCC1, "rt.tp", "Xrt: thread index within its TM";
    RT_TM = 0xCC2, "rt.tm", "Xrt: TM index within its chip";
    RT_CHIP = 0xCC3, "rt.chip", "Xrt: chip index on the board";
    RT_NTP = 0xCC4, "rt.ntp", "Xrt: threads per TM";
    RT_NTM = 0xCC5, "rt.ntm", "Xrt: TMs per chip";
    RT_NCHIPS = 0xCC6, "rt.nchips", "Xrt: chips on the board";
    RT_NTHREADS = 0xCC7, "rt.nthreads", "Xrt: threads on the board";
    SSTATUS = 0x100, "sstatus", "supervisor status (named for the assembler; no S-mode: access traps)";
    SIE = 0x104, "sie", "supervisor interrupt enable";
    STVEC = 0x105, "stvec", "supervisor trap vector";
    SSCRATCH = 0x140, "sscratch", "supervisor scratch";
    SEPC = 0x141, "sepc", "supervisor exception pc";
    SCAUSE = 0x142, "scause", "supervisor trap cause";
    STVAL = 0x143, "stval", "supervisor trap value";
    SIP = 0x144, "sip", "supervisor interrupt pending";
    SATP = 0x180, "satp", "address translation (named for the assembler; no S-mode: access traps)";
    MSTATUS = 0x300, "mstatus", "machine status";
    MISA = 0x301, "misa", "ISA and extensions";
    MEDELEG = 0x302, "medeleg", "machine exception delegation (no S-mode: access traps)";
    MIDELEG = 0x303, "mideleg", "machine interrupt delegation (no S-mode: access traps)";
    MIE = 0x304, "mie", "machine interrupt enable";
    MTVEC = 0x305, "mtvec", "machine trap vector";
    MCOUNTEREN = 0x306, "mcounteren", "machine counter enable (no U-mode: access traps)";
    MSTATUSH = 0x310, "mstatush", "machine status, high half";
    MSCRATCH = 0x340, "mscratch", "machine scratch";
    MEPC = 0x341, "mepc", "machine exception pc";
    MCAUSE = 0x342, "mcause", "machine trap cause";
    MTVAL = 0x343, "mtval", "machine trap value";
    MIP = 0x344, "mip", "machine interrupt pending (no interrupts: reads 0)";
    PMPCFG0 = 0x3A0, "pmpcfg0", "physical memory protection configuration 0 (no PMP entries: reads 0, writes ignored)";
    PMPADDR0 = 0x3B0, "pmpaddr0", "physical memory protection address 0 (reads 0, writes ignored)";
    MCYCLE = 0xB00, "mcycle", "machine cycle counter";
    MINSTRET = 0xB02, "minstret", "machine instructions retired";
    MCYCLEH = 0xB80, "mcycleh", "machine cycle counter, high half";
    MINSTRETH = 0xB82, "minstreth", "machine instructions retired, high half";
    MVENDORID = 0xF11, "mvendorid", "vendor id";
    MARCHID = 0xF12, "marchid", "architecture id";
    MIMPID = 0xF13, "mimpid", "implementation id";
    MHARTID = 0xF14, "mhartid", "hart id (equals rt.tid)";
}

/// The name of a CSR number, if it has one.
pub fn csr_name(number: u16) -> Option<&'static str> {
    CSRS.iter().find(|c| c.number == number).map(|c| c.name)
}

/// The number of a CSR name.
pub fn csr_number(name: &str) -> Option<u16> {
    CSRS.iter().find(|c| c.name == name).map(|c| c.number)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_numbers_are_unique() {
        for (i, a) in CSRS.iter().enumerate() {
            for b in &CSRS[i + 1..] {
                assert_ne!(a.number, b.number, "{} and {}", a.name, b.name);
                assert_ne!(a.name, b.name);
            }
            assert!(a.number < 4096);
        }
    }
}
