# Lunar Surface Access Module (crewed, Apollo-like): REFERENCE.md "Vehicles",
# from Fisher & Striepe, AAS 07-119.
name: LSAM
mass_kg: 42284          # in low lunar orbit, descent propellant included
propellant_kg: 17399    # descent propellant at LLO (2,269 kg remain at landing in the reference)
main_engine:
  count: 4
  thrust_n: 66700       # per engine
  isp_s: 440
  throttle_min: 0.10
  throttle_max: 1.0
rcs:                    # 4 clusters of 4; listed, unused by the 3DOF simulation
  count: 16
  thrust_n: 445
  isp_s: 317
hda:                    # hazard tolerances of the landing gear (hda/hda.h)
  footprint_diameter_m: 12
  max_slope_deg: 10
  max_roughness_m: 0.30
