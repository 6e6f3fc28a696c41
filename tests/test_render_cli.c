/* test_render_cli.c — `wormcrawl render` through the CLI binary (WC_CLI): bad options and
 * unreadable input give clear errors, exit codes 2/1 and no output or temporary left behind;
 * good runs write the number of frames the time window and frame rate imply, at the size asked
 * for; side-by-side comparison draws a worm in each half. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"

#include <dirent.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "movie/movie.h"
#include "render/render.h"


static void rm_rf(const char *p) {
    char cmd[8400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", p);
    tu_run(cmd, NULL);
}

/* Run `wormcrawl render ARGS` with stderr captured; returns the exit status. */
static int run_render(const char *args, char **out) {
    char cmd[16800];
    snprintf(cmd, sizeof cmd, "'%s' render %s 2>&1", tu_cli(), args);
    return tu_run(cmd, out);
}

/* Decode a PNG file with libpng; returns RGB (caller frees) and its size. */
static unsigned char *read_png(const char *path, int *w, int *h) {
    png_image im;
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&im, path)) return NULL;
    im.format = PNG_FORMAT_RGB;
    unsigned char *b = malloc(PNG_IMAGE_SIZE(im));
    if (!b || !png_image_finish_read(&im, NULL, b, 0, NULL)) {
        free(b);
        png_image_free(&im);
        return NULL;
    }
    *w = (int)im.width;
    *h = (int)im.height;
    return b;
}

static int count_frames(const char *dir) {
    DIR *d = opendir(dir);
    if (!d) return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strncmp(e->d_name, "frame_", 6) == 0) n++;
    closedir(d);
    return n;
}

typedef struct bad_case {
    const char *opts;  /* after INPUT and -o OUT */
    int status;
    const char *needle;/* expected in the message */
} bad_case;

static void t_bad_options(void **state) {
    (void)state;
    const char *in = tu_fixture("render/tiny.wcon");
    char out[4096];
    snprintf(out, sizeof out, "%s", tu_tmppath("render_bad.mp4"));
    const bad_case cases[] = {
        {"--size 0x480", 2, "--size"},
        {"--size 640x0", 2, "--size"},
        {"--size 640", 2, "--size"},
        {"--size 641x480", 2, "even"},
        {"--camera orbit", 2, "camera"},
        {"--fps 0", 2, "--fps"},
        {"--from 2 --to 1", 2, "--to"},
        {"--compare-mode sideways", 2, "compare-mode"},
        {"--bogus", 2, "--bogus"},
        {"--from 50", 1, "outside the recording"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char args[8192], *msg = NULL;
        snprintf(args, sizeof args, "'%s' -o '%s' %s", in, out, cases[i].opts);
        int st = run_render(args, &msg);
        print_message("[%s] -> %d: %s", cases[i].opts, st, msg ? msg : "");
        assert_int_equal(st, cases[i].status);
        assert_non_null(msg);
        assert_non_null(strstr(msg, cases[i].needle));
        assert_non_null(strstr(msg, "wormcrawl render"));
        free(msg);
        assert_false(tu_exists(out));
        assert_int_equal(tu_leftovers(out), 0);
    }
}

static void t_unreadable_input(void **state) {
    (void)state;
    char out[4096], dir[4096], junk[4096];
    snprintf(out, sizeof out, "%s", tu_tmppath("render_unreadable.mp4"));
    snprintf(dir, sizeof dir, "%s", tu_tmppath("render_unreadable_dir"));
    snprintf(junk, sizeof junk, "%s", tu_tmppath("render_junk.wcon"));
    assert_int_equal(tu_write_file(junk, "{\"units\": not json", 18), 0);
    const char *inputs[3] = {"/nonexistent/worm.wcon", junk, "/"}; /* missing, malformed, no worm.wcon */
    for (int i = 0; i < 3; i++)
        for (int o = 0; o < 2; o++) {
            const char *target = o ? dir : out;
            char args[8192], *msg = NULL;
            snprintf(args, sizeof args, "'%s' -o '%s'", inputs[i], target);
            int st = run_render(args, &msg);
            print_message("%s -> %d: %s", inputs[i], st, msg ? msg : "");
            assert_int_equal(st, 1);
            assert_non_null(msg);
            assert_non_null(strstr(msg, inputs[i][1] == 'n' ? "/nonexistent/worm.wcon" : inputs[i]));
            free(msg);
            assert_false(tu_exists(target));
            assert_int_equal(tu_leftovers(target), 0);
        }
    unlink(junk);
}

/* OSMesa is loaded only when rendering: a missing library is a one-line error (exit 1) that
 * names it, nothing is written, and commands that do not render never need it. */
static void t_osmesa_missing(void **state) {
    (void)state;
    const char *in = tu_fixture("render/tiny.wcon");
    char out[4096], cmd[16800], *msg = NULL;
    snprintf(out, sizeof out, "%s", tu_tmppath("render_nomesa.mp4"));
    snprintf(cmd, sizeof cmd, "WORMCRAWL_OSMESA=/nonexistent/libOSMesa.so.8 '%s' render '%s' -o '%s' 2>&1", tu_cli(), in, out);
    int st = tu_run(cmd, &msg);
    print_message("without OSMesa -> %d: %s", st, msg ? msg : "");
    assert_int_equal(st, 1);
    assert_non_null(msg);
    assert_non_null(strstr(msg, "cannot load OSMesa"));
    assert_non_null(strstr(msg, "/nonexistent/libOSMesa.so.8"));
    int lines = 0;
    for (const char *c = msg; *c; c++) lines += *c == '\n';
    assert_int_equal(lines, 1);
    free(msg);
    assert_false(tu_exists(out));
    assert_int_equal(tu_leftovers(out), 0);
    /* not needed by commands that do not render, and not even loaded by them */
    snprintf(cmd, sizeof cmd, "WORMCRAWL_OSMESA=/nonexistent/libOSMesa.so.8 '%s' info '%s' >/dev/null 2>&1", tu_cli(), in);
    assert_int_equal(tu_run(cmd, NULL), 0);
    snprintf(cmd, sizeof cmd, "LD_DEBUG=libs '%s' --version 2>&1 | grep -c 'calling init:.*libOSMesa' || true", tu_cli());
    msg = NULL;
    assert_int_equal(tu_run(cmd, &msg), 0);
    assert_non_null(msg);
    assert_int_equal(atoi(msg), 0);
    free(msg);
}

/* 0.3 s of recording at 10 fps -> frames at 0, 0.1, 0.2, 0.3 s: 4 PNGs of the size asked for. */
static void t_png_directory(void **state) {
    (void)state;
    const char *in = tu_fixture("render/tiny.wcon");
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", tu_tmppath("render_frames"));
    rm_rf(dir);
    char args[8192], *msg = NULL;
    snprintf(args, sizeof args, "'%s' -o '%s' --fps 10 --size 160x120 --quiet", in, dir);
    assert_int_equal(run_render(args, &msg), 0);
    free(msg);
    assert_int_equal(count_frames(dir), 4);
    assert_int_equal(tu_leftovers(dir), 0);
    char f0[4200], f3[4200];
    snprintf(f0, sizeof f0, "%s/frame_000000.png", dir);
    snprintf(f3, sizeof f3, "%s/frame_000003.png", dir);
    int w = 0, h = 0, w3 = 0, h3 = 0;
    unsigned char *a = read_png(f0, &w, &h), *b = read_png(f3, &w3, &h3);
    assert_non_null(a);
    assert_non_null(b);
    assert_int_equal(w, 160);
    assert_int_equal(h, 120);
    assert_int_equal(w3, 160);
    assert_memory_not_equal(a, b, (size_t)160 * 120 * 3); /* the worm moved */
    free(a);
    free(b);
    /* again into the same directory: the frames are replaced (2 at 5 fps over 0.2 s... 0..0.2) */
    snprintf(args, sizeof args, "'%s' -o '%s' --fps 10 --to 0.1 --size 160x120 --quiet", in, dir);
    assert_int_equal(run_render(args, &msg), 0);
    free(msg);
    assert_int_equal(count_frames(dir), 2);
    /* a directory holding anything else is not replaced */
    char foreign[4200];
    snprintf(foreign, sizeof foreign, "%s/notes.txt", dir);
    assert_int_equal(tu_write_file(foreign, "keep", 4), 0);
    snprintf(args, sizeof args, "'%s' -o '%s' --fps 10 --size 160x120 --quiet", in, dir);
    assert_int_equal(run_render(args, &msg), 1);
    assert_non_null(strstr(msg, "refusing"));
    free(msg);
    assert_true(tu_exists(foreign));
    assert_int_equal(count_frames(dir), 2);
    assert_int_equal(tu_leftovers(dir), 0);
    rm_rf(dir);
}

/* Side by side: each half holds a head marker (default head colour, drawn exactly). */
static void t_compare_side_by_side(void **state) {
    (void)state;
    const char *in = tu_fixture("render/tiny.wcon");
    char png[4096];
    snprintf(png, sizeof png, "%s", tu_tmppath("render_compare.png"));
    unlink(png);
    char args[8192], *msg = NULL;
    snprintf(args, sizeof args, "'%s' --compare '%s' -o '%s' --size 320x240 --quiet", in, in, png);
    assert_int_equal(run_render(args, &msg), 0);
    free(msg);
    int w = 0, h = 0;
    unsigned char *img = read_png(png, &w, &h);
    assert_non_null(img);
    assert_int_equal(w, 320);
    render_def d = render_default_def();
    int left = 0, right = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            if (memcmp(img + ((size_t)y * w + x) * 3, d.head_rgb, 3) == 0) {
                if (x < w / 2) left++;
                else right++;
            }
    assert_true(left > 3);
    assert_true(right > 3);
    free(img);
    unlink(png);
    /* overlay mode: one panel */
    snprintf(args, sizeof args, "'%s' --compare '%s' --compare-mode overlay -o '%s' --size 320x240 --quiet", in,
             in, png);
    assert_int_equal(run_render(args, &msg), 0);
    free(msg);
    assert_true(tu_exists(png));
    unlink(png);
}

static void t_mp4_frames(void **state) {
    (void)state;
    if (tu_run("command -v ffmpeg >/dev/null 2>&1 && command -v ffprobe >/dev/null 2>&1", NULL) != 0) {
        print_message("SKIP: ffmpeg/ffprobe not installed\n");
        skip();
    }
    const char *in = tu_fixture("render/tiny.wcon");
    char mp4[4096];
    snprintf(mp4, sizeof mp4, "%s", tu_tmppath("render_cli.mp4"));
    unlink(mp4);
    char args[8192], *msg = NULL;
    snprintf(args, sizeof args, "'%s' -o '%s' --fps 20 --size 160x120 --camera plate --quiet", in, mp4);
    assert_int_equal(run_render(args, &msg), 0);
    free(msg);
    assert_int_equal(tu_leftovers(mp4), 0);
    char cmd[4400], *out = NULL;
    snprintf(cmd, sizeof cmd,
             "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
             "stream=nb_read_frames,width,height,r_frame_rate -of default=nw=1 '%s'",
             mp4);
    assert_int_equal(tu_run(cmd, &out), 0);
    print_message("%s", out);
    assert_non_null(strstr(out, "nb_read_frames=7\n")); /* 0.3 s x 20 fps + 1 */
    assert_non_null(strstr(out, "width=160\n"));
    assert_non_null(strstr(out, "height=120\n"));
    assert_non_null(strstr(out, "r_frame_rate=20/1"));
    free(out);
    unlink(mp4);
}

/* The recorded worm: 1 s at 30 fps from t = 1 s -> 31 frames. */
static void t_recorded_worm(void **state) {
    (void)state;
    TU_SHARED_OR_SKIP(wcon, "wt2/CB4853_short.wcon");
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", tu_tmppath("render_cb4853"));
    rm_rf(dir);
    char args[8192], *msg = NULL;
    snprintf(args, sizeof args, "'%s' -o '%s' --from 1 --to 2 --size 160x120 --quiet", wcon, dir);
    int st = run_render(args, &msg);
    if (st != 0) print_message("%s", msg ? msg : "");
    assert_int_equal(st, 0);
    free(msg);
    assert_int_equal(count_frames(dir), 31);
    rm_rf(dir);
}

/* A scene file is simulated, then rendered: 0.5 s at 10 fps -> 6 frames, and the worm moves. */
static void t_scene_input(void **state) {
    (void)state;
    char scene[4096], dir[4096];
    snprintf(scene, sizeof scene, "%s", tu_tmppath("render_short.scene"));
    snprintf(dir, sizeof dir, "%s", tu_tmppath("render_scene_frames"));
    rm_rf(dir);
    const char *text = "[scene]\nname = short\n[run]\nduration_s = 0.5\n";
    assert_int_equal(tu_write_file(scene, text, strlen(text)), 0);
    char args[8400], *msg = NULL;
    snprintf(args, sizeof args, "'%s' -o '%s' --fps 10 --size 160x120 --camera plate --quiet", scene, dir);
    int st = run_render(args, &msg);
    if (st != 0) print_message("%s", msg ? msg : "");
    assert_int_equal(st, 0);
    free(msg);
    assert_int_equal(count_frames(dir), 6);
    char f0[4200], f5[4200];
    snprintf(f0, sizeof f0, "%s/frame_000000.png", dir);
    snprintf(f5, sizeof f5, "%s/frame_000005.png", dir);
    int w = 0, h = 0;
    unsigned char *a = read_png(f0, &w, &h), *b = read_png(f5, &w, &h);
    assert_non_null(a);
    assert_non_null(b);
    assert_memory_not_equal(a, b, (size_t)w * h * 3);
    free(a);
    free(b);
    /* the same scene through `wormcrawl run`, then its output directory as INPUT */
    char rundir[4096], png[4096], cmd[16800];
    snprintf(rundir, sizeof rundir, "%s", tu_tmppath("render_run_dir"));
    snprintf(png, sizeof png, "%s", tu_tmppath("render_run.png"));
    rm_rf(rundir);
    snprintf(cmd, sizeof cmd, "'%s' run '%s' -o '%s' -q 2>&1", tu_cli(), scene, rundir);
    assert_int_equal(tu_run(cmd, NULL), 0);
    snprintf(args, sizeof args, "'%s' -o '%s' --size 160x120 --quiet", rundir, png);
    assert_int_equal(run_render(args, &msg), 0);
    free(msg);
    unsigned char *img = read_png(png, &w, &h);
    assert_non_null(img);
    assert_int_equal(w, 160);
    free(img);
    unlink(png);
    rm_rf(rundir);
    /* a broken scene: exit 1 with the scene's own FILE:LINE message, nothing written */
    const char *bad = "[run]\nduration_s = banana\n";
    assert_int_equal(tu_write_file(scene, bad, strlen(bad)), 0);
    rm_rf(dir);
    snprintf(args, sizeof args, "'%s' -o '%s' --fps 10 --size 160x120 --camera plate --quiet", scene, dir);
    assert_int_equal(run_render(args, &msg), 1);
    assert_non_null(strstr(msg, "duration_s"));
    free(msg);
    assert_false(tu_exists(dir));
    assert_int_equal(tu_leftovers(dir), 0);
    unlink(scene);
}

/* `wormcrawl run SCENE --movie OUT.mp4`: the run's outputs plus a movie with one frame per
 * simulated frame (0.5 s at the scene's 30 fps -> 16 frames) */
static void t_run_movie(void **state) {
    (void)state;
    if (tu_run("command -v ffmpeg >/dev/null 2>&1 && command -v ffprobe >/dev/null 2>&1", NULL) != 0) {
        print_message("SKIP: ffmpeg/ffprobe not installed\n");
        skip();
    }
    char scene[4096], rundir[4096], mp4[4096], cmd[16800], *out = NULL;
    snprintf(scene, sizeof scene, "%s", tu_tmppath("run_movie.scene"));
    snprintf(rundir, sizeof rundir, "%s", tu_tmppath("run_movie_dir"));
    snprintf(mp4, sizeof mp4, "%s", tu_tmppath("run_movie.mp4"));
    rm_rf(rundir);
    unlink(mp4);
    const char *text = "[scene]\nname = short\n[run]\nduration_s = 0.5\n";
    assert_int_equal(tu_write_file(scene, text, strlen(text)), 0);
    snprintf(cmd, sizeof cmd, "'%s' run '%s' -o '%s' --movie '%s' --movie-size 160x120 -q 2>&1", tu_cli(), scene, rundir, mp4);
    int st = tu_run(cmd, &out);
    if (st) print_message("%s", out ? out : "");
    free(out);
    assert_int_equal(st, 0);
    char sum[4200];
    snprintf(sum, sizeof sum, "%s/summary.json", rundir);
    assert_true(tu_exists(sum));
    snprintf(cmd, sizeof cmd,
             "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
             "stream=nb_read_frames,width,height -of default=nw=1 '%s'", mp4);
    assert_int_equal(tu_run(cmd, &out), 0);
    assert_non_null(strstr(out, "nb_read_frames=16\n"));
    assert_non_null(strstr(out, "width=160\n"));
    free(out);
    /* the movie is drawn from the simulation in memory, as `render SCENE` draws it, and it is
     * the movie `render RUNDIR` draws from the files the run wrote: the same bytes */
    char other[4200];
    snprintf(other, sizeof other, "%s", tu_tmppath("run_movie_b.mp4"));
    const char *inputs[2] = {rundir, scene};
    for (int k = 0; k < 2; k++) {
        unlink(other);
        assert_int_equal(tu_cli_run(NULL, "render '%s' -o '%s' --size 160x120 -q", inputs[k], other), 0);
        size_t na = 0, nb = 0;
        char *a = tu_read_file(mp4, &na), *b = tu_read_file(other, &nb);
        assert_non_null(a);
        assert_non_null(b);
        if (na != nb || memcmp(a, b, na) != 0) fail_msg("run --movie differs from render %s", inputs[k]);
        free(a);
        free(b);
    }
    unlink(other);
    /* a movie name that is not .mp4 is a usage error and nothing is written */
    rm_rf(rundir);
    snprintf(cmd, sizeof cmd, "'%s' run '%s' -o '%s' --movie '%s.avi' -q 2>&1", tu_cli(), scene, rundir, mp4);
    assert_int_equal(tu_run(cmd, NULL), 2);
    assert_false(tu_exists(rundir));
    unlink(mp4);
    unlink(scene);
}

/* Write a scene file of 0.5 s with one behaviour; returns its path (static buffer per name). */
static const char *short_scene(const char *file, const char *name, const char *behaviour) {
    static char paths[2][4096];
    static int k;
    char *p = paths[k++ % 2];
    snprintf(p, 4096, "%s", tu_tmppath(file));
    char text[512];
    snprintf(text, sizeof text, "[scene]\nname = %s\n[run]\nduration_s = 0.5\n[timeline]\nevents = 0 %s\n", name,
             behaviour);
    assert_int_equal(tu_write_file(p, text, strlen(text)), 0);
    return p;
}

/* 1 when the left halves (x < w/2) of two RGB PNG files are the same. */
static int same_left_half(const char *a, const char *b) {
    int wa, ha, wb, hb;
    unsigned char *pa = read_png(a, &wa, &ha), *pb = read_png(b, &wb, &hb);
    assert_non_null(pa);
    assert_non_null(pb);
    int same = wa == wb && ha == hb;
    for (int y = 0; y < ha && same; y++)
        same = memcmp(pa + (size_t)y * wa * 3, pb + (size_t)y * wb * 3, (size_t)(wa / 2) * 3) == 0;
    free(pa);
    free(pb);
    return same;
}

/* Issue 11: `render runA --compare runB` labelled runA's panel with runB's behaviour (one static
 * buffer held the labels of both run directories). Each source keeps its own labels: runA's
 * panel is the same whatever it is compared with, and the loaded sources say so. */
static void t_compare_keeps_labels(void **state) {
    (void)state;
    char dir[2][4096], png[2][4096];
    const char *scenes[2] = {short_scene("lab_a.scene", "crawler", "forward"), short_scene("lab_b.scene", "backer", "reversal")};
    for (int k = 0; k < 2; k++) {
        snprintf(dir[k], sizeof dir[k], "%s", tu_tmppath(k ? "lab_b_dir" : "lab_a_dir"));
        snprintf(png[k], sizeof png[k], "%s", tu_tmppath(k ? "lab_ab.png" : "lab_aa.png"));
        rm_rf(dir[k]);
        assert_int_equal(tu_cli_run(NULL, "run '%s' -o '%s' -q", scenes[k], dir[k]), 0);
    }
    /* A beside A, and A beside B: A's (left) panel must not change */
    assert_int_equal(tu_cli_run(NULL, "render '%s' --compare '%s' -o '%s' --size 320x120 -q", dir[0], dir[0], png[0]), 0);
    assert_int_equal(tu_cli_run(NULL, "render '%s' --compare '%s' -o '%s' --size 320x120 -q", dir[0], dir[1], png[1]), 0);
    assert_true(same_left_half(png[0], png[1]));
    /* the library: two run directories loaded one after the other keep their own labels */
    movie_source a, b;
    char err[1024];
    assert_int_equal(movie_source_load(dir[0], NULL, &a, err, sizeof err), 0);
    assert_int_equal(movie_source_load(dir[1], NULL, &b, err, sizeof err), 0);
    assert_string_equal(a.label[0], "forward");
    assert_string_equal(b.label[0], "reversal");
    assert_string_equal(a.title, "simulated: crawler");
    assert_string_equal(b.title, "simulated: backer");
    movie_source_free(&a);
    movie_source_free(&b);
    for (int k = 0; k < 2; k++) {
        rm_rf(dir[k]);
        unlink(png[k]);
        unlink(scenes[k]);
    }
}

/* The medium comes from the input: a scene's drag.medium, a run directory's summary.json, a
 * WCON file's metadata "media"; --medium overrides it. A swimmer's frame is drawn in the
 * liquid's colour (blue over red), a crawler's on agar (red over blue). */
static void t_medium_from_input(void **state) {
    (void)state;
    /* names: rft/'s table, then the words of free-text WCON media */
    assert_int_equal(movie_medium_of_name("buffer"), RENDER_MEDIUM_LIQUID);
    assert_int_equal(movie_medium_of_name("viscous:1000"), RENDER_MEDIUM_LIQUID);
    assert_int_equal(movie_medium_of_name("agar-2pct"), RENDER_MEDIUM_AGAR);
    assert_int_equal(movie_medium_of_name("NGM agar plate"), RENDER_MEDIUM_AGAR);
    assert_int_equal(movie_medium_of_name("M9"), RENDER_MEDIUM_LIQUID);
    assert_int_equal(movie_medium_of_name("OP50 lawn"), -1);
    assert_int_equal(movie_medium_of_name(""), -1);
    const char *media[2] = {"buffer", "agar-2pct"};
    const int want[2] = {RENDER_MEDIUM_LIQUID, RENDER_MEDIUM_AGAR};
    for (int k = 0; k < 2; k++) {
        char scene[4096], rundir[4096], png[4096], cmd[16800], text[256], args[8400], *msg = NULL;
        snprintf(scene, sizeof scene, "%s", tu_tmppath("render_medium.scene"));
        snprintf(rundir, sizeof rundir, "%s", tu_tmppath("render_medium_run"));
        snprintf(png, sizeof png, "%s", tu_tmppath("render_medium.png"));
        snprintf(text, sizeof text, "[scene]\nname = m\n[run]\nduration_s = 0.3\n[drag]\nmedium = %s\n", media[k]);
        assert_int_equal(tu_write_file(scene, text, strlen(text)), 0);
        movie_load_def ld = movie_load_default_def();
        movie_source s;
        char err[1024] = "";
        /* the scene file itself */
        assert_int_equal(movie_source_load(scene, &ld, &s, err, sizeof err), WC_OK);
        assert_int_equal(s.medium, want[k]);
        assert_string_equal(s.medium_name, media[k]);
        movie_source_free(&s);
        /* its run directory (summary.json), and the run's worm.wcon alone (metadata "media") */
        rm_rf(rundir);
        snprintf(cmd, sizeof cmd, "'%s' run '%s' -o '%s' -q 2>&1", tu_cli(), scene, rundir);
        assert_int_equal(tu_run(cmd, NULL), 0);
        assert_int_equal(movie_source_load(rundir, &ld, &s, err, sizeof err), WC_OK);
        assert_int_equal(s.medium, want[k]);
        movie_source_free(&s);
        char wcon[4200];
        snprintf(wcon, sizeof wcon, "%s/worm.wcon", rundir);
        assert_int_equal(movie_source_load(wcon, &ld, &s, err, sizeof err), WC_OK);
        assert_int_equal(s.medium, want[k]);
        movie_source_free(&s);
        /* overridden */
        ld.medium_set = 1;
        ld.medium = RENDER_MEDIUM_AGAR + RENDER_MEDIUM_LIQUID - want[k];
        assert_int_equal(movie_source_load(rundir, &ld, &s, err, sizeof err), WC_OK);
        assert_int_equal(s.medium, ld.medium);
        movie_source_free(&s);
        /* the rendered frame: the corner's colour, and the medium named on stderr */
        snprintf(args, sizeof args, "'%s' -o '%s' --size 160x120", rundir, png);
        assert_int_equal(run_render(args, &msg), 0);
        assert_non_null(strstr(msg, k == 0 ? "in liquid (buffer)" : "on agar (agar-2pct)"));
        free(msg);
        int w = 0, h = 0;
        unsigned char *img = read_png(png, &w, &h);
        assert_non_null(img);
        const unsigned char *c = img + ((size_t)(h / 2) * w + 4) * 3; /* left edge, mid height */
        print_message("%s: background rgb %d %d %d\n", media[k], c[0], c[1], c[2]);
        if (want[k] == RENDER_MEDIUM_LIQUID) assert_true(c[2] > c[0]);
        else assert_true(c[0] > c[2]);
        free(img);
        snprintf(args, sizeof args, "'%s' -o '%s' --size 160x120 --medium %s", rundir, png, k == 0 ? "agar" : "liquid");
        assert_int_equal(run_render(args, &msg), 0);
        assert_non_null(strstr(msg, k == 0 ? "on agar," : "in liquid,"));
        free(msg);
        unlink(png);
        rm_rf(rundir);
        unlink(scene);
    }
    /* a scene naming no medium is drawn on agar */
    char scene[4096], err[1024] = "";
    snprintf(scene, sizeof scene, "%s", tu_tmppath("render_nomedium.scene"));
    const char *text = "[scene]\nname = n\n[run]\nduration_s = 0.2\n[drag]\nmedium =\nalpha_t_Ns_m2 = 3.2\n";
    assert_int_equal(tu_write_file(scene, text, strlen(text)), 0);
    movie_load_def ld = movie_load_default_def();
    movie_source s;
    int rc = movie_source_load(scene, &ld, &s, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, WC_OK);
    assert_int_equal(s.medium, RENDER_MEDIUM_AGAR);
    movie_source_free(&s);
    unlink(scene);
}

/* render --compare: each panel draws its worm's centre-of-mass path so far (INPUT blue, OTHER
 * orange, exact colours at the line's core); a single worm draws none. */
static int count_rgb(const unsigned char *img, int w, int h, int x0, int x1, const unsigned char rgb[3]) {
    int n = 0;
    for (int y = 0; y < h; y++)
        for (int x = x0; x < x1; x++) n += memcmp(img + ((size_t)y * w + x) * 3, rgb, 3) == 0;
    (void)h;
    return n;
}

static void t_compare_paths(void **state) {
    (void)state;
    char scene[1024], rundir[1024], png[1024], cmd[4096], args[4096], *msg = NULL;
    snprintf(scene, sizeof scene, "%s", tu_tmppath("render_paths.scene"));
    snprintf(rundir, sizeof rundir, "%s", tu_tmppath("render_paths_run"));
    snprintf(png, sizeof png, "%s", tu_tmppath("render_paths.png"));
    const char *text = "[scene]\nname = p\n[run]\nduration_s = 3\n";
    assert_int_equal(tu_write_file(scene, text, strlen(text)), 0);
    rm_rf(rundir);
    snprintf(cmd, sizeof cmd, "'%s' run '%s' -o '%s' -q 2>&1", tu_cli(), scene, rundir);
    assert_int_equal(tu_run(cmd, NULL), 0);
    const unsigned char blue[3] = {40, 90, 200}, orange[3] = {230, 120, 20};
    snprintf(args, sizeof args, "'%s' --compare '%s' -o '%s' --from 2.9 --size 320x240 --camera plate --quiet", rundir,
             rundir, png);
    assert_int_equal(run_render(args, &msg), 0);
    free(msg);
    int w = 0, h = 0;
    unsigned char *img = read_png(png, &w, &h);
    assert_non_null(img);
    int bl = count_rgb(img, w, h, 0, w / 2, blue), br = count_rgb(img, w, h, w / 2, w, blue);
    int ol = count_rgb(img, w, h, 0, w / 2, orange), orr = count_rgb(img, w, h, w / 2, w, orange);
    print_message("paths: blue %d px left, %d right; orange %d left, %d right\n", bl, br, ol, orr);
    assert_true(bl > 10 && orr > 10);
    assert_int_equal(br, 0);
    assert_int_equal(ol, 0);
    free(img);
    snprintf(args, sizeof args, "'%s' -o '%s' --from 2.9 --size 320x240 --camera plate --quiet", rundir, png);
    assert_int_equal(run_render(args, &msg), 0);
    free(msg);
    img = read_png(png, &w, &h);
    assert_non_null(img);
    assert_int_equal(count_rgb(img, w, h, 0, w, blue) + count_rgb(img, w, h, 0, w, orange), 0);
    free(img);
    unlink(png);
    rm_rf(rundir);
    unlink(scene);
}

static void t_help(void **state) {
    (void)state;
    char *msg = NULL;
    assert_int_equal(run_render("--help", &msg), 0);
    assert_non_null(strstr(msg, "--camera follow|plate"));
    assert_non_null(strstr(msg, "--compare"));
    free(msg);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_bad_options),       cmocka_unit_test(t_unreadable_input),
        cmocka_unit_test(t_png_directory),     cmocka_unit_test(t_compare_side_by_side),
        cmocka_unit_test(t_mp4_frames),        cmocka_unit_test(t_recorded_worm),
        cmocka_unit_test(t_scene_input),       cmocka_unit_test(t_help),
        cmocka_unit_test(t_run_movie),        cmocka_unit_test(t_osmesa_missing),
        cmocka_unit_test(t_compare_keeps_labels), cmocka_unit_test(t_medium_from_input), cmocka_unit_test(t_compare_paths),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
