/* fuzz_scene.c — scene files (scene_load: inih, key table, values, [sweep]); a scene that loads is
 * built into a model (scene_build) unless it replays a file. Checks: a one-line error naming the
 * file, or a scene that builds or fails cleanly. */
#include "fuzz_common.h"
#include "scenes/scene.h"
#include "sim/sim.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    const char *path = fz_write("fuzz.scene", data, size);
    static scene sc; /* large: keep it off the stack */
    char err[1024] = "";
    int rc = scene_load(path, &sc, err, sizeof err);
    if (rc != WC_OK) {
        FZ_CHECK(err[0] && !strchr(err, '\n'), "scene_load rc %d, message '%s'", rc, err);
        FZ_CHECK(strstr(err, "fuzz.scene") != NULL, "message does not name the file: %s", err);
        return 0;
    }
    if (sc.replay_file[0]) return 0; /* would read another file: not this target's business */
    sim_model *m = NULL;
    rc = scene_build(&sc, &m, err, sizeof err);
    if (rc == WC_OK) {
        FZ_CHECK(m != NULL, "scene_build succeeded without a model");
        sim_model_free(m);
    } else {
        FZ_CHECK(err[0] && !strchr(err, '\n'), "scene_build rc %d, message '%s'", rc, err);
    }
    return 0;
}
