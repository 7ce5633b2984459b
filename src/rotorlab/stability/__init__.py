"""Stability of linear (time-periodic) delay systems: regenerative chatter.

Modules
-------
system              DelaySystem, Structure/ModalStructure, controllers, RegenerativeModel
semidiscretization  zeroth/first-order semi-discretization (Insperger & Stepan 2002, 2004)
fulldiscretization  first-order full-discretization (Ding et al. 2010)
spectral            Chebyshev collocation of the monodromy operator (periodic systems) and
                    of the infinitesimal generator (autonomous systems, Breda et al. 2005)
tlusty              exact Tlusty-Tobias lobes and D-subdivision for single-delay systems
lobes               lobe diagrams by root-finding on depth, multipliers, stability maps
adaptive            error control: every boundary / multiplier at a second resolution,
                    refined to a tolerance (a-posteriori estimate; floquet_label uses it)
frf_fit             modal parameters from measured FRFs
frf_io              tap-test FRF readers: CSV with units, UFF 58 (optional pyuff)
frf_lobes           zeroth-order frequency-domain lobes from an FRF (Tlusty-Tobias;
                    Altintas & Budak 1995 for milling)
fractional          Oustaloup approximation of s^lambda (band in Hz; the one implementation
                    lives in rotorlab.control.fractional)
benchmark_models    the standard milling and turning test cases of the literature
"""

from rotorlab.stability.system import (
    DelaySystem,
    ModalStructure,
    RegenerativeModel,
    StateSpaceController,
    Structure,
    fractional_pd_controller,
    pd_controller,
)

__all__ = [
    "DelaySystem",
    "ModalStructure",
    "RegenerativeModel",
    "StateSpaceController",
    "Structure",
    "fractional_pd_controller",
    "pd_controller",
]
