"""Section II of the paper: the mathematics every controller of fxtsym is built from.

* :mod:`.errors`       the errors raised for bad input (each names the value and the rule)
* :mod:`.scalar`       tau (5), phi (11), h (21), sign*h (Lemma 2.1), beta and beta' (15), once,
  over a SymPy (exact) and a CasADi (safe floating-point) backend; the symbols are explained there
* :mod:`.numeric`      the float64 NumPy API ``fxtsym.tau``, ``fxtsym.phi``, ``fxtsym.h``
* :mod:`.general`      Section II.B: plants (12)-(13), the sliding variable (14), the law (20)
* :mod:`.expressions`  SymPy expressions evaluated on CasADi symbols
* :mod:`.so3`          skew, quaternions, rotation matrices
* :mod:`.files`        the output-folder rule of every command and atomic files (not mathematics:
  the bottom layer, so that every command can use it)
* :mod:`.interrupt`    Ctrl-C that keeps finished work (SIGINT handling of the command line)
"""
