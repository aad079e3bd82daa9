# A program without `_start`: the linker cannot choose an entry point.
main:
	ret
