/* response.c - see response.h. */
#include "response.h"

#include <errno.h>
#include <math.h>
#include <string.h>

#include "../model/divergence.h"
#include "../model/invariant.h"

#include "dtoa.h"

/* Longest number we write plus a separator. */
#define NUMBER_BOUND (DTOA_MAXLEN + 1)

size_t api_result_json_bound(const sim_request *req, dyn_model m, size_t samples)
{
    sim_series layout[SIM_SERIES_COUNT];
    size_t series = (size_t)sim_series_layout(req, m, layout);
    /* numbers + separators, per-series name/brackets/scratch, the rest */
    return series * (samples * NUMBER_BOUND + DTOA_BUFSIZE + 64) + 4096;
}

size_t api_response_bound(const api_request *req)
{
    const size_t n = req->sim.samples;
    size_t total = 4096;
    for (int i = 0; i < req->model_count; i++) {
        /* JSON run, or CSV rows: the same numbers plus a model name per row */
        total += api_result_json_bound(&req->sim, req->models[i], n) + n * 32;
        if (i > 0) /* divergence: two arrays */
            total += 2 * (n * NUMBER_BOUND + DTOA_BUFSIZE + 64) + 512;
    }
    return total;
}

static void write_array(outbuf *b, const double *v, size_t n)
{
    outbuf_putc(b, '[');
    outbuf_doubles(b, v, n, ',', 0);
    outbuf_putc(b, ']');
}

static void write_robot(outbuf *b, const robot_params *p)
{
    robot_params copy = *p;
    outbuf_putc(b, '{');
    for (int i = 0; i < ROBOT_PARAM_COUNT; i++) {
        outbuf_printf(b, "%s\"%s\":", i ? "," : "", robot_param_names[i]);
        outbuf_double(b, *robot_param_ref(&copy, i), 0);
    }
    outbuf_putc(b, '}');
}

static void write_run(outbuf *b, const api_request *req, const sim_result *r)
{
    /* api_response_bound counted req->sim.samples numbers per series */
    MS_INVARIANT(r->samples == req->sim.samples);
    outbuf_puts(b, "{\"model\":");
    outbuf_json_string(b, dyn_model_name(r->model));
    outbuf_puts(b, ",\"robot\":");
    write_robot(b, &r->robot);
    outbuf_puts(b, ",\"series\":{");
    for (int k = 0; k < r->series_count; k++) {
        outbuf_printf(b, "%s\"%s\":", k ? "," : "", sim_series_name(r->series[k]));
        write_array(b, r->data + (size_t)k * r->samples, r->samples);
    }
    outbuf_puts(b, "},\"units\":{");
    for (int k = 0; k < r->series_count; k++)
        outbuf_printf(b, "%s\"%s\":\"%s\"", k ? "," : "", sim_series_name(r->series[k]),
                      sim_series_unit(r->series[k]));
    const sim_stats *st = &r->stats;
    outbuf_printf(b, "},\"stats\":{\"method\":\"%s\",\"rtol\":", sim_method_name(st->method));
    outbuf_double(b, st->rtol, 0); /* the shortest form: 1e-12, not 9.9999999999999998e-13 */
    outbuf_puts(b, ",\"atol\":");
    outbuf_double(b, st->atol, 0);
    outbuf_printf(b,
                  ",\"steps\":%ld,\"rhs_evals\":%ld,\"error_test_fails\":%ld,\"nonlinear_fails\":%ld,"
                  "\"restarts\":%ld,\"wall_time_s\":%.6g",
                  st->steps, st->rhs_evals, st->error_test_fails, st->nonlinear_fails, st->restarts, st->wall_seconds);
    if (st->slip_checked) { /* null: no sample needed more than mu */
        outbuf_puts(b, ",\"slip_onset_t\":");
        if (isnan(st->slip_onset_t))
            outbuf_puts(b, "null");
        else
            outbuf_double(b, st->slip_onset_t, 0);
    }
    outbuf_puts(b, "}}");
}

static int finish(outbuf *b)
{
    return outbuf_failed(b) ? -ENOMEM : 0;
}

int api_write_simulate_json(outbuf *b, const api_request *req, const sim_result *r)
{
    write_run(b, req, r);
    return finish(b);
}

int api_write_compare_json(outbuf *b, const api_request *req, const sim_result *runs)
{
    outbuf_puts(b, "{\"reference\":");
    outbuf_json_string(b, dyn_model_name(req->models[0]));
    outbuf_puts(b, ",\"runs\":{");
    for (int i = 0; i < req->model_count; i++) {
        outbuf_printf(b, "%s\"%s\":", i ? "," : "", dyn_model_name(req->models[i]));
        write_run(b, req, &runs[i]);
    }
    outbuf_puts(b, "},\"divergence\":{");
    for (int i = 1; i < req->model_count; i++) {
        divergence d;
        int rc = divergence_compute(&runs[0], &runs[i], &d);
        if (rc != 0)
            return rc;
        MS_INVARIANT(d.samples == req->sim.samples);
        outbuf_printf(b, "%s\"%s\":{\"position\":", i > 1 ? "," : "", dyn_model_name(req->models[i]));
        write_array(b, d.position, d.samples);
        outbuf_puts(b, ",\"heading\":");
        write_array(b, d.heading, d.samples);
        outbuf_puts(b, ",\"max_position\":");
        outbuf_double(b, d.max_position, 0);
        outbuf_puts(b, ",\"final_position\":");
        outbuf_double(b, d.final_position, 0);
        outbuf_puts(b, ",\"max_heading\":");
        outbuf_double(b, d.max_heading, 0);
        outbuf_puts(b, ",\"final_heading\":");
        outbuf_double(b, d.final_heading, 0);
        outbuf_putc(b, '}');
        divergence_free(&d);
    }
    outbuf_puts(b, "}}");
    return finish(b);
}

/* One row per sample: [model,] the series' j-th values (stride `samples`
 * through the series blocks), empty cells up to `columns`. */
static void csv_rows(outbuf *b, const sim_result *r, const char *model_column, int columns)
{
    MS_INVARIANT(r->series_count <= columns);
    const size_t name = model_column ? strlen(model_column) : 0;
    for (size_t j = 0; j < r->samples; j++) {
        if (model_column) {
            outbuf_append(b, model_column, name);
            outbuf_putc(b, ',');
        }
        outbuf_doubles_strided(b, r->data + j, r->samples, (size_t)r->series_count, ',', 1);
        for (int s = r->series_count; s < columns; s++)
            outbuf_putc(b, ',');
        outbuf_putc(b, '\n');
    }
}

/* The names of r's series; the other runs of the request have a prefix of them. */
static void csv_header(outbuf *b, int with_model, const sim_result *r)
{
    if (with_model)
        outbuf_puts(b, "model,");
    for (int k = 0; k < r->series_count; k++)
        outbuf_printf(b, "%s%s", k ? "," : "", sim_series_name(r->series[k]));
    outbuf_putc(b, '\n');
}

int api_write_simulate_csv(outbuf *b, const sim_result *r)
{
    csv_header(b, 0, r);
    csv_rows(b, r, NULL, r->series_count);
    return finish(b);
}

int api_write_compare_csv(outbuf *b, const api_request *req, const sim_result *runs)
{
    int widest = 0;
    for (int i = 1; i < req->model_count; i++)
        if (runs[i].series_count > runs[widest].series_count)
            widest = i;
    const int columns = runs[widest].series_count;
    csv_header(b, 1, &runs[widest]);
    for (int i = 0; i < req->model_count; i++) {
        MS_INVARIANT(runs[i].samples == req->sim.samples); /* as the bound assumed */
        for (int k = 0; k < runs[i].series_count; k++) /* a prefix of the header */
            MS_INVARIANT(runs[i].series[k] == runs[widest].series[k]);
        csv_rows(b, &runs[i], dyn_model_name(req->models[i]), columns);
    }
    return finish(b);
}
