# Mnemonics that do not exist, with suggestions.
	.text
	addd a0, a1, a2
	fadd.d fa0, fa1, fa2
	amoadd.w.qa a0, a1, (a2)
	rt.boxx t0, a0
	flibbertigibbet
