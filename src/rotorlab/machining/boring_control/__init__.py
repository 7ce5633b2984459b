"""Active chatter control of boring bars (thesis chapter 8): the application room.

Modules
-------
spec      BoringControlSpec: process, cutting point, actuator (Table 8.1), band-pass filter,
          design and simulation settings
plant     BarPlant (eq 8.1-8.5, 8.19-8.25 as matrices), Controller (PD eq 8.30, PD^lambda
          eq 8.31, loop shaping), the Pade design model (sec. 8.5.3 a)
verify    closed-loop stability of the delay system: exact argument principle for the
          stationary bar (fractional power exact), monodromy multipliers for periodic cases
design    loop shaping (Glover-McFarlane on the Pade model), PD and PD^lambda: stability
          map first guess, then scipy Nelder-Mead/Powell on the simulated peak force
          subject to stability and a settling bound (Figure 8.8)
simulate  glue to the shared cutting simulator rotorlab.machining.cutting_sim (geometry
          tables for SB, RB thesis/consistent chip forms and the bore error; GL fractional term)
study     run_boring_study: the chapter-8 workflow as one API function
"""
