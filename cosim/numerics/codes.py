"""Integer codes shared by the compiled kernels and the Python layer that fills them.

Compiled code cannot dispatch on Python classes. The code that fills the kernels' arrays uses
them: :mod:`cosim.numerics`, 3 modules of ``cosim.model``, 5 of ``cosim.solve`` and
``cosim.clinical.physiological.model``; scenario files and the public API use the classes of
:mod:`cosim.model.boundary_conditions` instead.
"""

# Kinds of vessel-end condition.
END_FLOW = 1            # prescribed Q(t) [m^3/s], positive in +x
END_PRESSURE = 2        # prescribed p(t) [Pa]
END_AREA = 3            # prescribed A(t) [m^2]
END_VELOCITY = 4        # prescribed u(t) [m/s], positive in +x (u = 0: closed end)
END_NONREFLECTING = 5   # incoming characteristic held at its initial value
END_RESISTANCE = 6      # terminal resistance: p = P_out + R q
END_RCR = 7             # three-element Windkessel: p = P_C + R_p q, C dP_C/dt = q - (P_C - P_out)/R_d
END_PERIODIC = 8        # the two ends of the vessel are joined (verification only)
END_JUNCTION = 9        # the end meets other vessels at a node (cosim.numerics.junctions)
END_REFLECTION = 10     # incoming characteristic = initial value - R_t (outgoing - initial)
END_PORT_P = 11         # a component's port that takes the flow q and returns the pressure:
#                         p = a + b (q - q_ref), the affine response (a, b, q_ref) in the
#                         parameter row, filled by the interface solve (cosim.numerics.ports)
END_PORT_Q = 12         # a component's port that takes the pressure p and returns the flow:
#                         q = a + g (p - p_ref), (a, g, p_ref) in the parameter row

TIME_DEPENDENT = (END_FLOW, END_PRESSURE, END_AREA, END_VELOCITY)

# Layout of the per-end parameter row (float64[4]) and state row (float64[4]).
PAR_R = 0          # RESISTANCE: R [Pa s/m^3];  RCR: R_p
PAR_RD = 1         # RCR: R_d [Pa s/m^3]
PAR_C = 2          # RCR: C [m^3/Pa]
PAR_POUT = 3       # RESISTANCE, RCR: P_out [Pa]
PAR_RT = 0         # REFLECTION: reflection coefficient R_t [-]
PAR_A = 0          # PORT_P, PORT_Q: the component's output at the reference input
PAR_SLOPE = 1      # PORT_P, PORT_Q: d(output)/d(input) of the affine response
PAR_REF = 2        # PORT_P, PORT_Q: the reference input
ST_PC = 0          # RCR: capacitor pressure P_C [Pa]
ST_WIN = 1         # NONREFLECTING, REFLECTION: the initial incoming invariant [m/s]
ST_WOUT = 2        # REFLECTION: the initial outgoing invariant [m/s]

# Limiters of the second-order reconstruction.
LIMITER_MINMOD = 0
LIMITER_MC = 1

# Status returned by the stepper.
OK = 0
FAIL_CFL = 1
FAIL_AREA = 2      # negative, NaN or out-of-range area, or NaN flow, in a cell
FAIL_NEWTON = 3    # a vessel-end solve did not converge
FAIL_EDGE = 4      # a reconstructed edge area is not positive
FAIL_JUNCTION = 5  # a junction solve did not converge
FAIL_FMU = 6       # an FMU call returned Discard, Error or Fatal (where = component)
FAIL_COUPLING = 7  # the interface solve with a component did not converge (where = component)

# Rows of the diagnostics array.
DIAG_COURANT = 0     # largest Courant number dt max(|u| + sqrt3 gamma) / dx seen
DIAG_NEWTON = 1      # Newton iterations, all vessel ends
DIAG_NEWTON_MAX = 2  # most Newton iterations of one solve
DIAG_JUNCTION = 3    # Newton iterations, all junctions
DIAG_SIZE = 4
