/* The machrt memory map as an ld.lld script, so the same objects linked by ld.lld --no-relax
   give byte-identical sections: the differential test of our linker (tests/tests/clang_interop.rs). */
ENTRY(_start)
SECTIONS {
  . = 0x80000000;
  .text : { *(.text .text.*) }
  . = ALIGN(0x1000);
  .rodata : { *(.rodata .rodata.* .srodata .srodata.*) }
  . = ALIGN(0x1000);
  .data : { *(.data .data.* .sdata .sdata.*) }
  .bss : { *(.sbss .sbss.* .bss .bss.* COMMON) }
}
