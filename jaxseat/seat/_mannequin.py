"""Numbers of the paper's mannequin (Table 2) and of the default head, shared by the body classes and
the anthropometric scaling.

Head defaults (see the docs, model/seat_extensions): head-and-neck mass 8.1 % of the whole body
(Winter, "Biomechanics and Motor Control of Human Movement", segment table after Dempster), the whole
body being the mannequin's 59.93 kg of segments plus that head; head height 0.130 of the stature
(Drillis and Contini's proportions, as drawn in Winter) for the stature 0.6223/0.340 m implied by
the mannequin's hip-to-neck torso; the centre of mass half-way up (Winter puts the head-neck centre
of mass at the ear canal); the radius of gyration 0.495 of the neck-to-centre distance (Winter).
The neck stiffness and damping are engineering values, not measurements.
"""

import math

DEG = math.pi / 180.0

TABLE2_MASS = (34.138, 17.844, 7.948)  # kg: torso (with neck, pelvis, arms), femur, shin
TABLE2_INERTIA = (1.3927, 0.3352, 0.1973)  # kg m² about each centre of mass
TABLE2_LENGTH = (0.6223, 0.5334, 0.4572)  # m
COM_FRACTION = (0.45, 0.433, 0.433)  # assumed, not published

MANNEQUIN_MASS = sum(TABLE2_MASS)  # kg, Table 2 segments (no head): 59.93
HEAD_MASS_FRACTION = 0.081  # Winter: head and neck / whole body
HEAD_MASS = HEAD_MASS_FRACTION / (1.0 - HEAD_MASS_FRACTION) * MANNEQUIN_MASS  # 5.28 kg
HEAD_LENGTH = 0.130 * TABLE2_LENGTH[0] / 0.340  # m, neck joint to vertex: 0.238
HEAD_COM_FRACTION = 0.5
HEAD_INERTIA = HEAD_MASS * (0.495 * HEAD_COM_FRACTION * HEAD_LENGTH) ** 2  # kg m², 0.0183
NECK_STIFFNESS = 40.0  # N m/rad
NECK_DAMPING = 1.0  # N m s/rad
