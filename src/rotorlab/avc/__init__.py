"""Active vibration control of the chapter-5 rotor: an application of :mod:`rotorlab.control`.

The toolkit (H-infinity, mu and D-K, loop shaping, adaptive feed-forward, estimators, the
actuator) lives in :mod:`rotorlab.control`; this room composes it for the thesis's rotor
(chapter 5), as :mod:`rotorlab.machining.ballscrew` does for chapter 6.

Modules
-------
plant       the reduced FE rotor with the electromagnetic actuator, misalignment forces and
            support-stiffness uncertainty (thesis eq 5.1-5.5, Table 5.1-5.2)
design      mu-synthesis by D-K iteration, matched derivative controller, adaptive feed-forward
            (LMS) with frequency tracking, ANF + Goertzel, the hybrid (thesis sec. 5.3-5.9)
simulation  sampled (200 Hz) closed-loop simulations of the designs
study       :func:`~rotorlab.avc.study.run_avc_study`: the whole chapter-5 study (``rotorlab avc``)
"""
