"""jaxseat: seat-occupant whole-body vibration with a nonlinear viscoelastic foam model, in JAX."""
