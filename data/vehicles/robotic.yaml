# Robotic lander: REFERENCE.md "Vehicles", from Fisher & Striepe, AAS 07-119.
# The engines are fixed (not gimbaled); the reference gives no throttle range,
# so the 10-100 % of the guidance requirement is used.
name: robotic
mass_kg: 5810           # in low lunar orbit
propellant_kg: 4186     # descent propellant
main_engine:
  count: 4
  thrust_n: 5338        # per engine
  isp_s: 309
  throttle_min: 0.10
  throttle_max: 1.0
rcs:                    # clusters 2.2 m from the centreline; unused by the 3DOF simulation
  count: 16
  thrust_n: 50
  isp_s: 170
hda:                    # hazard tolerances of the landing gear (hda/hda.h)
  footprint_diameter_m: 4
  max_slope_deg: 10
  max_roughness_m: 0.30
