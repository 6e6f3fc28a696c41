/* samples.h — small valid files of every format wormcrawl reads, written from code (no data
 * files in the repository): the fuzz targets' seed corpora (tests/fuzz/fuzz_seeds.c) and the
 * originals that tests/bad/make_bad.c damages. Each writer returns 0, or -1 when the file could
 * not be written. Skeletons are a smooth crawling-like wave in micrometres.
 * Linked as wc_samples (wormcrawl writers + libmatio + HDF5 + libzip); no cmocka. */
#ifndef WC_SAMPLES_H
#define WC_SAMPLES_H

#include <stddef.h>

/* WCON text: nframes frames of npts points, t in s, x/y in mm (variant 0), or with ox/oy offsets,
 * cx/cy, head/ventral, metadata and a custom key (variant 1), or two worms in two records
 * (variant 2). */
int smp_wcon(const char *path, int nframes, int npts, int variant);
/* The same WCON (variant 0) as the single entry of a zip archive. */
int smp_wcon_zip(const char *path, int nframes, int npts);
/* Two chunks linked by files.next inside one zip archive ("a.wcon" -> "b.wcon"). */
int smp_wcon_zip_chunked(const char *path, int nframes, int npts);
/* CSV skeletons (frame,t_s,x0_um,...), frame 2 empty (no skeleton). */
int smp_csv(const char *path, int nframes, int npts);
/* NumPy kymogram: nframes x nangles joint angles; '<f8' C order (variant 0), '>f4' Fortran
 * order (variant 1), version 2.0 header (variant 2). */
int smp_npy(const char *path, int nframes, int nangles, int variant);
/* Worm Tracker 2 features file: worm.posture.skeleton.x/y (npts x nframes), worm.morphology.length,
 * info.video.resolution.fps = 30, info.experiment.worm.strain; mat_version 0x0100 = v5
 * (compressed or not), 0x0200 = v7.3 (HDF5). */
int smp_wt2_mat(const char *path, int mat_version, int compressed, int nframes, int npts);
/* Eigenworm amplitudes timeSeriesNoNaN (6 x nframes). */
int smp_eigen_mat(const char *path, int mat_version, int nframes);
/* The 7 x 48 eigenworm basis (eigenWorms). */
int smp_basis_mat(const char *path);
/* Tierpsy HDF5: featuresN (/coordinates/skeletons, skeleton_id) or skeletons (/skeleton,
 * has_skeleton) layout, nworms worms of nframes rows, npts points, fps/microns_per_pixel
 * attributes; compressed = Tierpsy's chunked zlib+shuffle+fletcher32 storage, else contiguous. */
int smp_tierpsy(const char *path, int featuresN, int compressed, int nworms, int nframes, int npts);
/* A featuresN file (one worm, 8 frames, 10 points) with extra_attrs more attributes of 100 doubles
 * on /trajectories_data, so that its header needs continuation chunks (3 keep them compact in the
 * newest format; more go to dense storage there), in HDF5's newest file format when latest
 * (version-2 object headers, "OHDR"/"OCHK", link messages), else the default (version 1). */
int smp_tierpsy_attrs(const char *path, int latest, int extra_attrs);

/* ---- damage (for tests/bad and the tests of the readers' guards) ---- */

/* In the MAT v5 file at path (compressed elements are inflated, patched and deflated again), the
 * first dimensions element reading rows x cols becomes new_rows x new_cols. Returns the number
 * of elements patched (0 = pattern not found), -1 on I/O error. */
int smp_patch_mat5_dims(const char *path, int rows, int cols, int new_rows, int new_cols);
/* A MAT v5 file holding one struct variable "worm" nested depth levels deep (field "a"). */
int smp_mat5_nested(const char *path, int depth);
/* A MAT v5 file whose one compressed variable "worm" is a double array of n zeros (a
 * decompression bomb: n = 5e7 is 400 MB from ~400 kB). */
int smp_mat5_zeros(const char *path, long long n);

/* A Tierpsy featuresN file of 5 rows whose skeleton array holds nskel all-zero skeletons of 49
 * points, chunked and deflated (a decompression bomb: 200,000 skeletons are 78 MB from ~100 kB). */
int smp_tierpsy_zeros(const char *path, long nskel);
/* A zip archive at zip_path holding the file src as entry (deflated at level 9). */
int smp_zip_file(const char *zip_path, const char *entry, const char *src);

#define SMP_MAT5 0x0100
#define SMP_MAT73 0x0200

#endif
