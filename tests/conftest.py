"""Test configuration: all tests run in float64 (enabled here, never by ``import jaxseat``)."""

import jax

jax.config.update("jax_enable_x64", True)
