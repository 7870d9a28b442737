/* The model the runtime is compiled for: the generated header of one model, chosen by the
 * build with -DFBM_MODEL_HEADER='"<model>_model.h"' and -Igenerated/<model>. It provides the
 * dimensions (FBM_NV, FBM_NB, FBM_NA, FBM_NT, FBM_NMOM), the laws' interface (FBM_NGAIN and
 * the FBM_GAIN_* offsets, FBM_NREF and the FBM_REF_* offsets, FBM_LAW_* input and output
 * indices, FBM_MODE_* numbers; codegen/contract.py is their one source), the work sizes
 * (FBM_SZ_ARG, _RES, _IW, _W), the model constants (FBM_Q_REST, FBM_TORQUE_LIMIT,
 * FBM_PATH_DIRECTION, FBM_PATH_LENGTH), FBM_FN(term), the name of a generated function, and
 * includes CasADi's header with the prototypes of the generated functions. */
#ifndef FBM_MODEL_H
#define FBM_MODEL_H

#ifndef FBM_MODEL_HEADER
#error "define FBM_MODEL_HEADER, e.g. -DFBM_MODEL_HEADER='\"planar3_model.h\"'"
#endif

#include FBM_MODEL_HEADER

/* Double precision only. The runtime passes double arrays to the generated functions, its
 * guards and tolerances are set for double, and the laws invert matrices that become
 * ill-conditioned near the singularities (docs/flight.md): a single-precision build
 * (-Dcasadi_real=float) is refused here rather than compiled with silent conversions. The
 * test: FBM_REAL_IS_<casadi_real> is defined (as 1) for `double` only. */
#define FBM_REAL_IS_double 1
#define FBM_CAT_(a, b) a##b
#define FBM_CAT(a, b) FBM_CAT_(a, b)
#if !FBM_CAT(FBM_REAL_IS_, casadi_real)
#error "casadi_real must be double: the single-precision build (casadi_real = float) is not supported, see docs/flight.md"
#endif
#undef FBM_REAL_IS_double

/* A zero-length array is not C99: work arrays have at least one element. */
#define FBM_ATLEAST1(n) ((n) > 0 ? (n) : 1)

#endif /* FBM_MODEL_H */
