"""C code generation for the fixed-time controller (``fxtsym generate``).

* :mod:`.emit`      CasADi CodeGenerator + deterministic post-processing (float rewrite)
* :mod:`.capi`      the small C API (structs, init/reset/step) rendered from ``templates/``
* :mod:`.names`     rules for generated identifiers and file names
* :mod:`.output`    safe, all-or-nothing writing of the output folder
* :mod:`.sources`   which fxtsym sources a generation depends on, and their sha256
* :mod:`.pipeline`  :func:`generate` = plan (build + validate) -> render -> write
* :mod:`.emulate`   float32 evaluation of an SX Function in generated-code order (the float reference)
* :mod:`.build`     compiling the generated C (host gcc, arm-none-eabi-gcc) and running it under
  QEMU; used by the tests and ``codegen/bench.py``
* :mod:`.crazyflie` ``fxtsym generate --target crazyflie``: the Crazyflie out-of-tree controller app
  (templates/crazyflie/), and fxtsym's minimal firmware headers for its tests
* :mod:`.native`    building host shared libraries from C text into a per-user, verified cache
  and loading them (``build_library``, ``load_library``); used by the simulator's c backend
"""
from .pipeline import PRECISIONS, default_out_dir, generate, plan, render

__all__ = ["generate", "plan", "render", "default_out_dir", "PRECISIONS"]
