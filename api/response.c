/* response.c - see response.h. */
#include "response.h"

#include <errno.h>

#include "../model/divergence.h"

#include "dtoa.h"

/* Longest number we write plus a separator. */
#define NUMBER_BOUND (DTOA_MAXLEN + 1)

size_t api_result_json_bound(dyn_model m, size_t samples)
{
    size_t series = m == DYN_EXACT ? SIM_SERIES_COUNT : SIM_SERIES_COMMON;
    /* numbers + separators, per-series name/brackets/scratch, the rest */
    return series * (samples * NUMBER_BOUND + DTOA_BUFSIZE + 64) + 4096;
}

size_t api_response_bound(const api_request *req)
{
    const size_t n = req->sim.samples;
    size_t total = 4096;
    for (int i = 0; i < req->model_count; i++) {
        /* JSON run, or CSV rows: the same numbers plus a model name per row */
        total += api_result_json_bound(req->models[i], n) + n * 32;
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
    outbuf_puts(b, "{\"model\":");
    outbuf_json_string(b, dyn_model_name(r->model));
    outbuf_puts(b, ",\"robot\":");
    write_robot(b, &r->robot);
    outbuf_puts(b, ",\"series\":{");
    for (int s = 0; s < r->series_count; s++) {
        outbuf_printf(b, "%s\"%s\":", s ? "," : "", sim_series_name((sim_series)s));
        write_array(b, sim_result_series(r, (sim_series)s), r->samples);
    }
    outbuf_puts(b, "},\"units\":{");
    for (int s = 0; s < r->series_count; s++)
        outbuf_printf(b, "%s\"%s\":\"%s\"", s ? "," : "", sim_series_name((sim_series)s),
                      sim_series_unit((sim_series)s));
    const sim_stats *st = &r->stats;
    outbuf_printf(b,
                  "},\"stats\":{\"method\":\"%s\",\"rtol\":%.17g,\"atol\":%.17g,\"steps\":%ld,"
                  "\"rhs_evals\":%ld,\"error_test_fails\":%ld,\"nonlinear_fails\":%ld,"
                  "\"restarts\":%ld,\"wall_time_s\":%.6g}}",
                  sim_method_name(req->sim.solver.method), req->sim.solver.rtol,
                  req->sim.solver.atol, st->steps, st->rhs_evals, st->error_test_fails,
                  st->nonlinear_fails, st->restarts, st->wall_seconds);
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

static void csv_rows(outbuf *b, const sim_result *r, const char *model_column, int columns)
{
    outbuf_reserve(b, r->samples * (size_t)columns * NUMBER_BOUND);
    for (size_t j = 0; j < r->samples; j++) {
        if (model_column) {
            outbuf_puts(b, model_column);
            outbuf_putc(b, ',');
        }
        for (int s = 0; s < columns; s++) {
            if (s)
                outbuf_putc(b, ',');
            if (s < r->series_count)
                outbuf_double(b, sim_result_series(r, (sim_series)s)[j], 1);
        }
        outbuf_putc(b, '\n');
    }
}

static void csv_header(outbuf *b, int with_model, int columns)
{
    if (with_model)
        outbuf_puts(b, "model,");
    for (int s = 0; s < columns; s++)
        outbuf_printf(b, "%s%s", s ? "," : "", sim_series_name((sim_series)s));
    outbuf_putc(b, '\n');
}

int api_write_simulate_csv(outbuf *b, const sim_result *r)
{
    csv_header(b, 0, r->series_count);
    csv_rows(b, r, NULL, r->series_count);
    return finish(b);
}

int api_write_compare_csv(outbuf *b, const api_request *req, const sim_result *runs)
{
    int columns = 0;
    for (int i = 0; i < req->model_count; i++)
        columns = runs[i].series_count > columns ? runs[i].series_count : columns;
    csv_header(b, 1, columns);
    for (int i = 0; i < req->model_count; i++)
        csv_rows(b, &runs[i], dyn_model_name(req->models[i]), columns);
    return finish(b);
}
