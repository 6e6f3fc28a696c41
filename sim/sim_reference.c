/* sim_reference.c — published gaits the simulated worms are measured against.
 *
 * Fang-Yen et al. 2010 (PNAS 107:20323, Fig. 2): undulation frequency, wavelength along the
 * body and curvature amplitude of young adult N2 in Newtonian dextran solutions from buffer
 * (1 mPa s) to 28 Pa s, the eight viscosities of their figure as read off it (the values
 * tabulated in the minimal_worm model of Cohen's group; the ends agree with their Table 1,
 * swimming 1.76 Hz and 1.54 L). In curvature amplitude x wavelength / (2 pi), the tangent-angle
 * amplitude, the gait changes far less (0.69 -> 0.86 rad): the amplitude rises mostly because
 * the wavelength shortens. */
#include "sim/sim.h"

static const sim_gait_point k_fangyen[] = {
    {1.0, 1.761, 1.516, 2.872},      {9.25, 1.597, 1.388, 3.126},    {121.6, 1.383, 1.328, 3.290},
    {303.4, 1.119, 1.239, 3.535},    {798.0, 0.790, 1.032, 4.772},   {1387.0, 0.650, 0.943, 4.817},
    {9016.0, 0.257, 0.856, 6.226},   {28054.0, 0.169, 0.799, 6.735},
};

int sim_reference_fangyen2010(const sim_gait_point **rows) {
    if (rows) *rows = k_fangyen;
    return (int)(sizeof k_fangyen / sizeof k_fangyen[0]);
}
