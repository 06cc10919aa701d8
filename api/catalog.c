/* catalog.c - see catalog.h. */
#include "catalog.h"

#include <errno.h>

#include "../model/dynamics.h"

#define ALL_MODELS "\"models\": [\"exact\", \"approximate\", \"approximate_nonholonomic\"]"

const api_preset api_presets[] = {
    {"figure4", "Figures 4 and 5: arbitrary constant torques (102)",
     "M = (0.05, 0.25, -0.05, 0.20) N m from rest. The exact model's centre of mass spirals "
     "into a point (Fig. 4); the pseudoinverse model runs on a circle with growing speed "
     "(Fig. 5, eq. (98)). The heading psi(t) is the same in all models (eq. (45)).",
     "{" ALL_MODELS ", \"torques\": {\"type\": \"constant\", \"values\": [0.05, 0.25, -0.05, 0.20]},"
     " \"t_end\": 4, \"samples\": 2001}"},
    {"figure6", "Figure 6: translation, torques (103)",
     "M = (0.02, 0.11, 0.04, -0.05) N m satisfies M1+M3 = M2+M4 (79): the body translates "
     "on a straight line in every model, but the wheel speeds differ between the models "
     "((80) against (85)).",
     "{" ALL_MODELS ", \"torques\": {\"type\": \"constant\", \"values\": [0.02, 0.11, 0.04, -0.05]},"
     " \"t_end\": 5, \"samples\": 501}"},
    {"figure7", "Figure 7: rotation about the centre of mass, torques (104)",
     "M = (0.07, -0.03, 0.03, -0.07) N m satisfies M2+M3 = M1+M4 = 0 (88): the centre of mass "
     "stays put and the body spins up as in (90); again the wheels differ ((89) against (92)).",
     "{" ALL_MODELS ", \"torques\": {\"type\": \"constant\", \"values\": [0.07, -0.03, 0.03, -0.07]},"
     " \"t_end\": 5, \"samples\": 501}"},
    {"step", "Step: agreement, then divergence",
     "Equal torques drive the robot straight ahead for 2 s; all models agree, since the "
     "torques satisfy (68) and (79). At t = 2 s the torques switch to (102) and the "
     "pseudoinverse model starts to drift from the exact one.",
     "{" ALL_MODELS ", \"torques\": {\"type\": \"piecewise_constant\", \"t\": [0, 2],"
     " \"values\": [[0.05, 0.05, 0.05, 0.05], [0.05, 0.25, -0.05, 0.20]]}, \"t_end\": 5, \"samples\": 1001}"},
    {"sine", "Sinusoidal torques",
     "Each wheel gets a sine torque with its own phase, so the robot weaves. The torques "
     "break (68) most of the time and the approximate model's path separates from the "
     "exact one while the non-holonomic variant keeps to it.",
     "{" ALL_MODELS ", \"torques\": {\"type\": \"sine\", \"offset\": [0.02, 0.02, 0.02, 0.02],"
     " \"amplitude\": [0.1, 0.1, 0.1, 0.1], \"frequency\": [0.5, 0.5, 0.5, 0.5],"
     " \"phase\": [0, 1.5707963267948966, 3.141592653589793, 4.71238898038469]}, \"t_end\": 6, \"samples\": 1201}"},
    {"ramp", "Ramp: torque on one wheel grows",
     "Wheel 1's torque ramps from 0 to 0.2 N m over 3 s while the others hold still. One "
     "driven wheel is the simplest way to break every special case of the paper.",
     "{" ALL_MODELS ", \"torques\": {\"type\": \"piecewise_linear\", \"t\": [0, 3],"
     " \"values\": [[0, 0, 0, 0], [0.2, 0, 0, 0]]}, \"t_end\": 4, \"samples\": 801}"},
};
const size_t api_preset_count = sizeof api_presets / sizeof api_presets[0];

int api_write_models(outbuf *b)
{
    outbuf_puts(b, "{\"models\":[");
    for (int m = 0; m < DYN_MODEL_COUNT; m++) {
        outbuf_puts(b, m ? ",{\"name\":" : "{\"name\":");
        outbuf_json_string(b, dyn_model_name((dyn_model)m));
        outbuf_puts(b, ",\"description\":");
        outbuf_json_string(b, dyn_model_description((dyn_model)m));
        outbuf_puts(b, ",\"equations\":");
        outbuf_json_string(b, dyn_model_equations((dyn_model)m));
        outbuf_printf(b, ",\"degrees_of_freedom\":%d}", m == DYN_EXACT ? 3 : 4);
    }
    outbuf_puts(b, "]}");
    return outbuf_failed(b) ? -ENOMEM : 0;
}

int api_write_presets(outbuf *b)
{
    outbuf_puts(b, "{\"presets\":[");
    for (size_t i = 0; i < api_preset_count; i++) {
        outbuf_puts(b, i ? ",{\"id\":" : "{\"id\":");
        outbuf_json_string(b, api_presets[i].id);
        outbuf_puts(b, ",\"title\":");
        outbuf_json_string(b, api_presets[i].title);
        outbuf_puts(b, ",\"description\":");
        outbuf_json_string(b, api_presets[i].description);
        outbuf_puts(b, ",\"request\":");
        outbuf_puts(b, api_presets[i].request);
        outbuf_putc(b, '}');
    }
    outbuf_puts(b, "]}");
    return outbuf_failed(b) ? -ENOMEM : 0;
}
