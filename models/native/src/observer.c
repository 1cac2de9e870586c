#include "observer.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "controller.h"
#include "limits.h"
#include "message.h"
#include "params.h"

static const int AC[6] = {0, 1, 2, 6, 7, 8};     /* lift coils (units A and C) */
static const int BD[6] = {3, 4, 5, 9, 10, 11};   /* search coils (units B and D) */

static int fail2(char *msg, const char *text, const char *a, double va, const char *b,
                 double vb) {
    char ra[32], rb[32];
    snprintf(msg, MESSAGE_MAX, text, a, repr_double(va, ra), b, repr_double(vb, rb));
    return 1;
}

int observer_check(const ObserverSettings *s, char *msg) {
    const char *pos_names[18] = {"z_ce", "m", "g", "tau", "R_nom", "T_rise", "T_descent",
                                 "z_approach", "v_approach", "f_bw", "T_id", "T_K", "T_hold",
                                 "ramp_start", "ramp_rate", "z_lift", "t_contact", "T_v"};
    double pos[18];
    int j;
    pos[0] = s->z_ce; pos[1] = s->m; pos[2] = s->g; pos[3] = s->tau; pos[4] = s->R_nom;
    pos[5] = s->T_rise; pos[6] = s->T_descent; pos[7] = s->z_approach;
    pos[8] = s->v_approach; pos[9] = s->f_bw; pos[10] = s->T_id; pos[11] = s->T_K;
    pos[12] = s->T_hold; pos[13] = s->ramp_start; pos[14] = s->ramp_rate; pos[15] = s->z_lift;
    pos[16] = s->t_contact; pos[17] = s->T_v;
    for (j = 0; j < 18; j++)
        if (check_positive(pos_names[j], pos[j], msg)) return 1;
    if (check_positive("T_off", s->T_off, msg) ||
        check_non_negative("T_settle", s->T_settle, msg) ||
        check_non_negative("meas_err", s->meas_err, msg) ||
        check_non_zero("K_f0", s->K_f0, msg) || check_non_zero("K3", s->K3, msg) ||
        check_finite("K2", s->K2, msg) || check_finite("x_hat", s->x_hat, msg) ||
        check_finite("y_hat", s->y_hat, msg) ||
        check_non_negative("t_still", s->t_still, msg) ||
        check_positive("f_att", s->f_att, msg) || check_positive("Ixx", s->Ixx, msg) ||
        check_positive("Iyy", s->Iyy, msg) || check_positive("Izz", s->Izz, msg) ||
        check_positive("T_mass", s->T_mass, msg) || check_positive("T_correct", s->T_correct, msg) ||
        check_non_negative("offset_u", s->offset_u, msg) ||
        check_non_negative("offset_i", s->offset_i, msg) ||
        check_non_negative("T_cal", s->T_cal, msg) ||
        check_non_negative("L_nom", s->L_nom, msg) ||
        check_non_negative("T_rate", s->T_rate, msg) ||
        check_finite("M_adjacent_nom", s->M_adjacent_nom, msg) ||
        check_finite("M_outer_nom", s->M_outer_nom, msg) ||
        check_positive("C_th", s->C_th, msg) || check_positive("R_th", s->R_th, msg) ||
        check_positive("T_mover", s->T_mover, msg) || check_finite("alpha_R", s->alpha_R, msg) ||
        check_non_negative("f_att_i", s->f_att_i, msg))
        return 1;
    if (!(s->z_approach < s->z_ce))
        return fail2(msg, "parameter %s = %s must be smaller than %s = %s", "z_approach",
                     s->z_approach, "z_ce", s->z_ce);
    if (!(s->ramp_start < 1.0 && 1.0 < s->ramp_end))
        return fail2(msg, "parameters %s = %s and %s = %s must bracket 1 (the lift-off at m g)",
                     "ramp_start", s->ramp_start, "ramp_end", s->ramp_end);
    if (!(s->z_lift < s->z_approach))
        return fail2(msg, "parameter %s = %s must be smaller than %s = %s", "z_lift",
                     s->z_lift, "z_approach", s->z_approach);
    if (!(s->T_id < s->T_rise))
        return fail2(msg, "parameter %s = %s must be smaller than %s = %s (the window lies "
                     "inside the rise)", "T_id", s->T_id, "T_rise", s->T_rise);
    if (!(s->meas_err < 1.0)) {
        char r[32];
        snprintf(msg, MESSAGE_MAX, "parameter meas_err = %s must be smaller than 1",
                 repr_double(s->meas_err, r));
        return 1;
    }
    if (!(s->adc_bits >= 0 && s->adc_bits <= ADC_BITS_MAX)) {
        snprintf(msg, MESSAGE_MAX, "parameter adc_bits = %d must be an integer in [0, %d]",
                 s->adc_bits, ADC_BITS_MAX);
        return 1;
    }
    return check_positive("adc_fs_u", s->adc_fs_u, msg) ||
           check_positive("adc_fs_i", s->adc_fs_i, msg) ||
           check_positive("adc_fs_search", s->adc_fs_search, msg) ||
           check_non_negative("adc_noise", s->adc_noise, msg) || check_limit(s->i_max, msg);
}

double obs_adc_read(double x, double noise, double lsb, int bits) {
    double top = pow(2.0, bits - 1);
    double code = rint((x + noise) / lsb);
    code = code < -top ? -top : (code > top - 1.0 ? top - 1.0 : code);
    return code * lsb;
}

void coil_weights(double x_hat, double y_hat, double tau, double c[12], double w[12]) {
    const double phases[3] = {-4 * PI / 3, 0.0, 4 * PI / 3};
    double k = PI / tau;
    int j;
    for (j = 0; j < 12; j++) c[j] = w[j] = 0.0;
    for (j = 0; j < 3; j++) {
        double ca = cos(k * x_hat + phases[j]);
        double cb = cos(k * y_hat + phases[j]);
        c[j] = ca;
        c[6 + j] = ca;
        w[3 + j] = cb;
        w[9 + j] = cb;
    }
}

void attitude_patterns(double x_hat, double y_hat, double tau, double P[3][12]) {
    const double phases[3] = {-4 * PI / 3, 0.0, 4 * PI / 3};
    double c[12], w[12], k = PI / tau;
    int a, j;
    coil_weights(x_hat, y_hat, tau, c, w);
    for (a = 0; a < 3; a++)
        for (j = 0; j < 12; j++) P[a][j] = 0.0;
    for (j = 0; j < 3; j++) {
        double q = sin(k * x_hat + phases[j]);
        P[0][j] = c[j];
        P[0][6 + j] = -c[j];
        P[1][3 + j] = w[3 + j];
        P[1][9 + j] = -w[3 + j];
        P[2][j] = q;
        P[2][6 + j] = -q;
    }
}

/* L P of a pattern for units of [[L, M1, M2], [M1, L, M1], [M2, M1, L]] blocks */
static void pattern_inductance(const double P[12], double L, double M1, double M2,
                               double out[12]) {
    const double block[3][3] = {{L, M1, M2}, {M1, L, M1}, {M2, M1, L}};
    int unit, r, m;
    for (unit = 0; unit < 4; unit++)
        for (r = 0; r < 3; r++) {
            double v = 0.0;
            for (m = 0; m < 3; m++) v += block[r][m] * P[3 * unit + m];
            out[3 * unit + r] = v;
        }
}

static void att_init(AttitudeObserver *o, const double P[3][12], const double G[3],
                     int inductive, const double LP[3][12], double T_rate) {
    memcpy(o->P, P, sizeof o->P);
    memcpy(o->G, G, sizeof o->G);
    memset(o->psi, 0, sizeof o->psi);
    memset(o->e, 0, sizeof o->e);
    o->inductive = inductive;
    memcpy(o->LP, LP, sizeof o->LP);
    o->T_rate = T_rate;
    memset(o->e_f, 0, sizeof o->e_f);
    memset(o->i_prev, 0, sizeof o->i_prev);
}

/* clipped (or NULL): the channels whose u or i reading sat at its ADC's rail; a pattern
 * reading one of them keeps its last EMF over the sample */
static void att_update(AttitudeObserver *o, const double u[12], const double i[12],
                       const double R[12], double h, const int *clipped) {
    int a, j;
    for (a = 0; a < 3; a++) {
        double e = 0.0;
        for (j = 0; j < 12; j++) e += o->P[a][j] * (u[j] - R[j] * i[j]);
        if (o->inductive) {     /* the pattern's own L di/dt off (the measured currents) */
            double eL = 0.0;
            for (j = 0; j < 12; j++) eL += o->LP[a][j] * (i[j] - o->i_prev[j]);
            e -= eL / h;
        }
        if (clipped)
            for (j = 0; j < 12; j++)
                if (clipped[j] && o->P[a][j] != 0.0) e = o->e[a];
        o->psi[a] += 0.5 * h * (e + o->e[a]);
        o->e[a] = e;
        if (o->T_rate > 0.0) o->e_f[a] += (h / o->T_rate) * (e - o->e_f[a]);
    }
    if (o->inductive) memcpy(o->i_prev, i, sizeof o->i_prev);
}

static void att_angles_rates(const AttitudeObserver *o, double z_hat, double k, double th[3],
                             double om[3]) {
    double f = exp(-k * z_hat);
    const double *e = o->T_rate > 0.0 ? o->e_f : o->e;
    int a;
    for (a = 0; a < 3; a++) {
        th[a] = o->psi[a] / (o->G[a] * f);
        om[a] = e[a] / (o->G[a] * f);
    }
}

double d_current(const double i[12], const double c[12]) {
    double s = 0.0;
    int j;
    for (j = 0; j < 6; j++) s += c[AC[j]] * i[AC[j]];
    return s / 3.0;
}

/* --- the flux observer ------------------------------------------------------------------ */
void flux_init(FluxObserver *o, double tau, double K_hat, double R_hat, const double w[12]) {
    o->k = PI / tau;
    o->K_hat = K_hat;
    o->R_hat = R_hat;
    memcpy(o->w, w, sizeof o->w);
    o->Lambda = 0.0;
    o->Lambda_prev = 0.0;
    o->s = 0.0;
}

void flux_update(FluxObserver *o, const double u[12], const double i[12], double h) {
    double s = 0.0;
    int j;
    for (j = 0; j < 6; j++) s += o->w[BD[j]] * (u[BD[j]] - o->R_hat * i[BD[j]]);
    o->Lambda_prev = o->Lambda;
    o->Lambda += 0.5 * h * (s + o->s);
    o->s = s;
}

/* flux_update with every weight shifted by t (search_weights) */
static void flux_update_shifted(FluxObserver *o, const double u[12], const double i[12],
                                double h, double t) {
    double s = 0.0;
    int j;
    for (j = 0; j < 6; j++) s += (o->w[BD[j]] + t) * (u[BD[j]] - o->R_hat * i[BD[j]]);
    o->Lambda_prev = o->Lambda;
    o->Lambda += 0.5 * h * (s + o->s);
    o->s = s;
}

static double flux_denominator(const FluxObserver *o) { return 3.0 * o->K_hat - o->k * o->Lambda; }

double flux_height(double Lambda, double K_hat, double k) {
    double r = (3.0 * K_hat - k * Lambda) / (3.0 * K_hat);
    return -log(r >= 1e-12 ? r : 1e-12) / k;
}

double flux_z_hat(const FluxObserver *o) { return flux_height(o->Lambda, o->K_hat, o->k); }

double flux_v_hat(const FluxObserver *o) { return o->s / flux_denominator(o); }

/* --- the quintic reference ----------------------------------------------------------------- */
void quintic_init(Quintic *q, double z0, double v0, double z1, double v1, double T) {
    double D = z1 - z0 - v0 * T;
    double Dv = (v1 - v0) * T;
    q->z0 = z0;
    q->v0 = v0;
    q->T = T;
    q->c3 = (10.0 * D - 4.0 * Dv) / (T * T * T);
    q->c4 = (-15.0 * D + 7.0 * Dv) / (T * T * T * T);
    q->c5 = (6.0 * D - 3.0 * Dv) / (T * T * T * T * T);
}

void quintic_at(const Quintic *q, double s, double out[3]) {
    s = s >= 0.0 ? s : 0.0;
    s = s <= q->T ? s : q->T;
    out[0] = q->z0 + s * (q->v0 + s * s * (q->c3 + s * (q->c4 + s * q->c5)));
    out[1] = q->v0 + s * s * (3.0 * q->c3 + s * (4.0 * q->c4 + s * 5.0 * q->c5));
    out[2] = s * (6.0 * q->c3 + s * (12.0 * q->c4 + s * 20.0 * q->c5));
}

double quintic_jerk(const Quintic *q, double s) {
    s = s >= 0.0 ? s : 0.0;
    s = s <= q->T ? s : q->T;
    return 6.0 * q->c3 + s * (24.0 * q->c4 + s * 60.0 * q->c5);
}

/* --- the controller ------------------------------------------------------------------------- */
int observer_init(ObserverLogic *lg, const ObserverSettings *s, char *msg) {
    double w;
    if (observer_check(s, msg)) return 1;
    memset(lg, 0, sizeof *lg);
    lg->s = *s;
    lg->k = PI / s->tau;
    w = 2.0 * PI * s->f_bw;
    lg->kp = 3.0 * w * w;
    lg->kd = 3.0 * w;
    lg->ki = w * w * w;
    lg->x_pos = s->x_hat;
    lg->y_pos = s->y_hat;
    coil_weights(s->x_hat, s->y_hat, s->tau, lg->c, lg->w);
    if (error_stream_init(&lg->meas, s->meas_err, "uniform", s->seed, 24, STREAM_OBSERVER_MEAS, msg))
        return 1;
    lg->bits = s->adc_bits;
    lg->lsb_u = lg->bits ? 2.0 * s->adc_fs_u / pow(2.0, lg->bits) : 0.0;
    lg->lsb_i = lg->bits ? 2.0 * s->adc_fs_i / pow(2.0, lg->bits) : 0.0;
    {
        double lsb_s = lg->bits ? 2.0 * s->adc_fs_search / pow(2.0, lg->bits) : 0.0;
        int j;
        for (j = 0; j < 12; j++) {
            int search = j % 6 >= 3;     /* B and D */
            lg->lsb[j] = search ? lsb_s : lg->lsb_u;
            lg->noise_u[j] = s->adc_noise * lg->lsb[j];
        }
    }
    if (error_stream_init(&lg->adc_u, lg->bits && s->adc_noise > 0 ? 1.0 : 0.0, "gaussian",
                          s->seed, 12, STREAM_OBSERVER_ADC_U, msg) ||
        error_stream_init(&lg->adc_i, lg->bits ? s->adc_noise * lg->lsb_i : 0.0, "gaussian",
                          s->seed, 12, STREAM_OBSERVER_ADC_I, msg))
        return 1;
    {   /* each reading's constant offset (uniform on +-offset_u, +-offset_i, per channel) */
        double o[24];
        int j;
        for (j = 0; j < 24; j++) o[j] = 0.0;
        if (s->offset_u > 0.0 || s->offset_i > 0.0) {
            ErrorStream st;
            if (error_stream_init(&st, 1.0, "uniform", s->seed, 24, STREAM_OBSERVER_OFFSET, msg))
                return 1;
            error_stream_draw(&st, o);
        }
        for (j = 0; j < 12; j++) {
            lg->off_u[j] = s->offset_u * o[j];
            lg->off_i[j] = s->offset_i * o[12 + j];
        }
    }
    attitude_patterns(s->x_hat, s->y_hat, s->tau, lg->P);
    {
        int a;
        for (a = 0; a < 3; a++)
            if (s->L_nom > 0.0)
                pattern_inductance(lg->P[a], s->L_nom, s->M_adjacent_nom, s->M_outer_nom,
                                   lg->LP[a]);
    }
    w = 2.0 * PI * s->f_att;
    lg->kp_a = w * w;
    lg->kd_a = 2.0 * w;
    lg->ki_a = 0.0;
    if (s->f_att_i > 0.0) {   /* poles (s + w_a)^2 (s + w_i) */
        double wi = 2.0 * PI * s->f_att_i;
        lg->kp_a = w * w + 2.0 * w * wi;
        lg->kd_a = 2.0 * w + wi;
        lg->ki_a = w * w * wi;
    }
    lg->J[0] = s->Ixx;
    lg->J[1] = s->Iyy;
    lg->J[2] = s->Izz;
    observer_reset(lg);
    return 0;
}

void observer_reset(ObserverLogic *lg) {
    const ObserverSettings *s = &lg->s;
    int j;
    flux_init(&lg->obs, s->tau, s->K_f0, s->R_nom, lg->w);
    {
        double G[3];
        G[0] = G_ROLL;
        G[1] = G_PITCH;
        G[2] = G_YAW;
        att_init(&lg->att, (const double (*)[12])lg->P, G, s->L_nom > 0.0,
                 (const double (*)[12])lg->LP, s->T_rate);
    }
    for (j = 0; j < 3; j++) lg->theta[j] = lg->omega[j] = lg->att_xi[j] = 0.0;
    lg->phase = OBS_IDLE;
    lg->hop = 0;
    lg->identified = !s->identify;
    lg->mode = LANDED;
    lg->t0 = 0.0;
    lg->z_a = lg->xi = 0.0;
    lg->n_still = 0;
    lg->armed = 0;
    lg->F = lg->F_rel = 0.0;
    lg->saturated = 0;
    lg->z_ref = lg->v_ref = 0.0;
    lg->z = lg->v = lg->v_f = 0.0;
    lg->v_still = 0.0;
    for (j = 0; j < 24; j++) lg->cal[j] = lg->cal_sum[j] = 0.0;
    lg->n_cal = lg->n_cal_sum = 0;
    lg->calibrated = s->T_cal <= 0.0;
    lg->m_hat = s->m;
    lg->T_cur = s->T_rise;
    for (j = 0; j < 10; j++) lg->mw[j] = 0.0;
    lg->mw_on = lg->mw_done = 0;
    lg->mw_n = lg->mw_d = lg->mw_da = 0;
    lg->mw_nb = lg->mw_ne = -1;
    lg->mw_j = 0.0;
    lg->w3_on = 0;
    for (j = 0; j < 4; j++) lg->w3[j] = 0.0;
    lg->gain = 1.0;
    for (j = 0; j < 4; j++) lg->sums[j] = 0.0;
    for (j = 0; j < 5; j++) lg->win[j] = 0.0;
    lg->win_on = lg->win_done = 0;
    lg->win_n = lg->win_d = lg->win_N = 0;
    lg->win_s = 0.0;
    lg->t_q = -1.0;
    for (j = 0; j < 12; j++) lg->i[j] = 0.0;
    for (j = 0; j < 12; j++) {
        lg->D[j] = 0.0;
        lg->R_coil[j] = s->R_nom;
    }
    lg->E = 1.0;
    lg->T_dx = 0.0;
    lg->th_sums[0] = lg->th_sums[1] = 0.0;
    lg->th_known = 0;
}

static void currents_for(const ObserverLogic *lg, double F, double z_hat, double K,
                         double out[12]) {
    Commutation com;
    com.tau = lg->s.tau;
    com.K_f0 = K;
    com.K2 = lg->s.K2;
    com.K3 = lg->s.K3;
    com.x_hat = lg->x_pos;
    com.y_hat = lg->y_pos;
    coil_currents(&com, F, z_hat, out);
}

void observer_set_position(ObserverLogic *lg, double x, double y) {
    if (x == lg->x_pos && y == lg->y_pos) return;
    if (!(isfinite(x) && isfinite(y))) return;   /* keep the last good position */
    lg->x_pos = x;
    lg->y_pos = y;
    coil_weights(x, y, lg->s.tau, lg->c, lg->w);
    memcpy(lg->obs.w, lg->w, sizeof lg->obs.w);
    attitude_patterns(x, y, lg->s.tau, lg->P);
    memcpy(lg->att.P, lg->P, sizeof lg->att.P);
    if (lg->s.L_nom > 0.0) {
        int a;
        for (a = 0; a < 3; a++)
            pattern_inductance(lg->P[a], lg->s.L_nom, lg->s.M_adjacent_nom, lg->s.M_outer_nom,
                               lg->LP[a]);
        memcpy(lg->att.LP, lg->LP, sizeof lg->att.LP);
    }
}

static double ramp_force(const ObserverLogic *lg, double t) {
    const ObserverSettings *s = &lg->s;
    double held = t - lg->t0 - s->T_hold;
    return s->m * s->g * (s->ramp_start + s->ramp_rate * (held >= 0.0 ? held : 0.0));
}

static void start_rise_for(ObserverLogic *lg, double t, double z0, double v0, double T) {
    lg->phase = OBS_RISE;
    lg->t0 = t;
    lg->T_cur = T;
    quintic_init(&lg->traj, z0, v0, lg->s.z_ce, 0.0, T);
    lg->xi = 0.0;
}

static void start_rise(ObserverLogic *lg, double t, double z0, double v0) {
    start_rise_for(lg, t, z0, v0, lg->s.T_rise);
}

static void start_approach(ObserverLogic *lg, double t, double z0, int armed) {
    lg->phase = OBS_APPROACH;
    lg->t0 = t;
    lg->z_a = z0;
    lg->n_still = 0;
    lg->armed = armed;
}

/* t of the search weights w_j + t with the least reading noise (observer.py) */
static double search_shift(const ObserverLogic *lg) {
    const ObserverSettings *s = &lg->s;
    double rel = s->meas_err * s->meas_err / 3.0 * (s->search_Ri ? 2.0 : 1.0);
    double R = lg->obs.R_hat, lu = lg->lsb[3], li = lg->lsb_i;
    double v0 = lu * lu * (1.0 / 12.0 + s->adc_noise * s->adc_noise);
    double num = 0.0, den = 0.0;
    int j;
    if (s->search_Ri) v0 += R * R * li * li * (1.0 / 12.0 + s->adc_noise * s->adc_noise);
    for (j = 0; j < 6; j++) {
        double v = v0 + rel * R * R * (lg->i[BD[j]] * lg->i[BD[j]]);
        num += lg->w[BD[j]] * v;
        den += v;
    }
    return den > 0.0 ? -num / den : 0.0;
}

/* one sample of the coils' thermal model; then each coil's R for the next sample */
static void coil_temperatures(ObserverLogic *lg, const double i[12], double h) {
    const ObserverSettings *s = &lg->s;
    double a = -expm1(-h / (s->R_th * s->C_th));
    int j;
    for (j = 0; j < 12; j++) lg->D[j] += (lg->R_coil[j] * (i[j] * i[j]) * s->R_th - lg->D[j]) * a;
    lg->E -= lg->E * a;
    for (j = 0; j < 12; j++) {
        if (lg->th_known) {
            double T = s->T_mover + lg->T_dx * lg->E + lg->D[j];
            lg->R_coil[j] = s->R_nom * (1.0 + s->alpha_R * (T - T_REF));
        } else {
            lg->R_coil[j] = lg->obs.R_hat;
        }
    }
}

static void identify(ObserverLogic *lg, double t, double h) {
    const ObserverSettings *s = &lg->s;
    FluxObserver *ob = &lg->obs;
    double t_lift, F0;
    if (lg->sums[1] > 0.0) {
        ob->R_hat = lg->sums[0] / lg->sums[1];
        if (s->coil_thermal) {   /* the coils' common start temperature from R_hat */
            double T_mean = T_REF + (ob->R_hat / s->R_nom - 1.0) / s->alpha_R;
            lg->T_dx = (T_mean - s->T_mover - lg->th_sums[0] / lg->sums[1]) /
                       (lg->th_sums[1] / lg->sums[1]);
            lg->th_known = 1;
        }
    }
    if (lg->sums[3] > 0.0) lg->gain = lg->sums[2] / lg->sums[3];
    /* z ~ (t - t0)^3 past lift-off: half the time to z_lift to reach z_lift / 8 */
    t_lift = lg->t_q >= 0.0 ? 2.0 * lg->t_q - t : t;
    t_lift = t_lift >= lg->t0 ? t_lift : lg->t0;
    F0 = ramp_force(lg, t_lift - 0.5 * h);
    ob->K_hat = s->K_f0 * s->m * s->g / (lg->gain * F0);
    lg->identified = 1;
}

static void flight_window(ObserverLogic *lg, double t, const double i[12], double h) {
    const ObserverSettings *s = &lg->s;
    FluxObserver *ob = &lg->obs;
    int n, d, N;
    if (!lg->win_on) {
        int N_id = (int)rint(s->T_id / h);
        int d1 = (int)rint(WINDOW_EDGE / (2.0 * h));
        lg->win_on = 1;
        lg->win_n = 0;
        lg->win_d = 2 * (d1 >= 1 ? d1 : 1);
        lg->win_N = N_id >= 3 * lg->win_d ? N_id : 3 * lg->win_d;
        lg->win[0] = ob->Lambda;
        lg->win[1] = lg->win[2] = lg->win[3] = lg->win[4] = 0.0;
        lg->win_s = t - lg->t0;
        return;
    }
    lg->win_n += 1;
    n = lg->win_n;
    d = lg->win_d;
    N = lg->win_N;
    if (n == d) lg->win[1] = ob->Lambda;
    if (n == N - d) lg->win[2] = ob->Lambda;
    if (2 * n > d && 2 * n <= 2 * N - d) {
        double i_d = d_current(i, lg->c);
        lg->win[3] += h * i_d;
        lg->win[4] += h * i_d * 0.5 * (ob->Lambda + ob->Lambda_prev);
    }
    if (n == N && lg->win[3] != 0.0) {
        double T = (N - d) * h;
        double dj = (d * h) * (d * h) / 24.0 *
                    (quintic_jerk(&lg->traj, lg->win_s + (N - 0.5 * d) * h) -
                     quintic_jerk(&lg->traj, lg->win_s + 0.5 * d * h));
        double K = ob->K_hat;
        int p;
        for (p = 0; p < WINDOW_ITERATIONS; p++) {
            double z0 = flux_height(lg->win[0], K, lg->k), z1 = flux_height(lg->win[1], K, lg->k);
            double z2 = flux_height(lg->win[2], K, lg->k), z3 = flux_height(ob->Lambda, K, lg->k);
            double dv = (z3 - z2) / (d * h) - (z1 - z0) / (d * h) - dj;
            K = (s->m * (s->g * T + dv) + lg->k * lg->win[4]) / (3.0 * lg->win[3]);
        }
        ob->K_hat = K;
        lg->z = flux_z_hat(ob);
        lg->v = flux_v_hat(ob);
        lg->win_done = 1;
    }
}

/* at rest with no current every reading is its offset: the means over T_cal after t_still */
static void calibrate(ObserverLogic *lg, const double u[12], const double i[12], double h) {
    int j;
    lg->n_cal += 1;
    if (lg->n_cal * h <= lg->s.t_still) return;
    for (j = 0; j < 12; j++) {
        lg->cal_sum[j] += u[j];
        lg->cal_sum[12 + j] += i[j];
    }
    lg->n_cal_sum += 1;
    if (lg->n_cal_sum * h >= lg->s.T_cal) {
        for (j = 0; j < 24; j++) lg->cal[j] = lg->cal_sum[j] / lg->n_cal_sum;
        lg->calibrated = 1;
    }
}

/* g T1 + v_b - v_a of the rise's window for the force constant K (observer.py) */
static double rise_excess(const ObserverLogic *lg, double K, double h) {
    int d = lg->mw_d, da = lg->mw_da;
    double va = (flux_height(lg->mw[1], K, lg->k) - flux_height(lg->mw[0], K, lg->k)) / (da * h);
    double vb = (flux_height(lg->mw[3], K, lg->k) - flux_height(lg->mw[2], K, lg->k)) / (d * h);
    double T1 = (2 * lg->mw_nb - d - da) * (0.5 * h);   /* between the blocks' midpoints */
    return lg->s.g * T1 + vb - va + (da * h) * (da * h) / 24.0 * lg->mw_j;
}

/* K_f0 and the mass from Newton over the rise's window and the hover's first T_mass
 * (observer.py _mass_window) */
static void mass_window(ObserverLogic *lg, double t, const double i[12], double h) {
    const ObserverSettings *s = &lg->s;
    FluxObserver *ob = &lg->obs;
    int n, d, nb, ne, j;
    double i_d, Lm;
    if (!lg->mw_on) {
        int d1 = (int)rint(MASS_EDGE / (2.0 * h));
        int da1 = (int)rint(MASS_START_EDGE / (2.0 * h));
        lg->mw_on = 1;
        lg->mw_n = 0;
        lg->mw_d = 2 * (d1 >= 1 ? d1 : 1);
        lg->mw_da = 2 * (da1 >= 1 ? da1 : 1);
        lg->mw[0] = ob->Lambda;
        for (j = 1; j < 10; j++) lg->mw[j] = 0.0;
        lg->mw_j = quintic_jerk(&lg->traj, t - lg->t0 + 0.5 * lg->mw_da * h);
        return;
    }
    lg->mw_n += 1;
    n = lg->mw_n;
    d = lg->mw_d;
    nb = lg->mw_nb;
    ne = lg->mw_ne;
    if (n == lg->mw_da) lg->mw[1] = ob->Lambda;
    if (nb >= 0 && n == nb - d) lg->mw[2] = ob->Lambda;
    if (nb >= 0 && n == nb) lg->mw[3] = ob->Lambda;
    if (nb >= 0 && n == ne - d) lg->mw[4] = ob->Lambda;
    if (nb >= 0 && n == ne) lg->mw[5] = ob->Lambda;
    i_d = d_current(i, lg->c);
    Lm = 0.5 * (ob->Lambda + ob->Lambda_prev);
    if (2 * n > lg->mw_da && (nb < 0 || 2 * n <= 2 * nb - d)) {
        lg->mw[6] += h * i_d;
        lg->mw[7] += h * i_d * Lm;
    } else if (nb >= 0 && 2 * n > 2 * nb - d && 2 * n <= 2 * ne - d) {
        lg->mw[8] += h * i_d;
        lg->mw[9] += h * i_d * Lm;
    }
    if (nb >= 0 && n == ne) {
        double T2 = (ne - nb) * h, dh = d * h;
        double K = ob->K_hat, M = lg->m_hat;
        int p;
        for (p = 0; p < MASS_ITERATIONS; p++) {
            double vb = (flux_height(lg->mw[3], K, lg->k) - flux_height(lg->mw[2], K, lg->k)) / dh;
            double ve = (flux_height(lg->mw[5], K, lg->k) - flux_height(lg->mw[4], K, lg->k)) / dh;
            double X1 = rise_excess(lg, K, h);
            double X2 = s->g * T2 + ve - vb;
            double det = X2 * lg->mw[6] - X1 * lg->mw[8];
            if (det == 0.0 || X2 == 0.0) break;
            K = lg->k * (X2 * lg->mw[7] - X1 * lg->mw[9]) / (3.0 * det);
            M = (3.0 * K * lg->mw[8] - lg->k * lg->mw[9]) / X2;
        }
        ob->K_hat = K;
        lg->m_hat = M;
        lg->mw_done = 1;
        lg->z = flux_z_hat(ob);
        lg->v = flux_v_hat(ob);
        start_rise_for(lg, t, lg->z, lg->v, s->T_correct);
        lg->w3_on = 0;
    }
}

/* in hover after the solve: the rise's window against a growing hover window (observer.py
 * _hover_mass) */
static void hover_mass(ObserverLogic *lg, const double i[12], double h) {
    const ObserverSettings *s = &lg->s;
    FluxObserver *ob = &lg->obs;
    double i_d, A3, B3, T3, X1, X3, det, K, M;
    if (!lg->w3_on) {
        lg->w3_on = 1;
        lg->w3[0] = lg->w3[1] = lg->w3[2] = 0.0;
        lg->w3[3] = lg->v_f;
        return;
    }
    i_d = d_current(i, lg->c);
    A3 = lg->w3[0] + h * i_d;
    B3 = lg->w3[1] + h * i_d * 0.5 * (ob->Lambda + ob->Lambda_prev);
    T3 = lg->w3[2] + h;
    lg->w3[0] = A3;
    lg->w3[1] = B3;
    lg->w3[2] = T3;
    if (T3 < s->T_mass) return;
    X1 = rise_excess(lg, ob->K_hat, h);
    X3 = s->g * T3 + lg->v_f - lg->w3[3];
    det = X3 * lg->mw[6] - X1 * A3;
    if (det == 0.0) return;
    K = lg->k * (X3 * lg->mw[7] - X1 * B3) / (3.0 * det);
    M = (3.0 * K * A3 - lg->k * B3) / X3;
    ob->K_hat += (h / s->T_K) * (K - ob->K_hat);
    lg->m_hat += (h / s->T_K) * (M - lg->m_hat);
}

/* lg->F and lg->i the phase asks for; 1 with the integrator's next value in *xi, or 0
 * when the phase has no feedback */
static int demand(ObserverLogic *lg, double t, double h, double *xi) {
    const ObserverSettings *s = &lg->s;
    double ref[3], e, a, z_hat;
    int j;
    switch (lg->phase) {
    case OBS_IDLE:
        lg->F = 0.0;
        for (j = 0; j < 12; j++) lg->i[j] = 0.0;
        return 0;
    case OBS_RAMP:
        lg->F = ramp_force(lg, t);
        currents_for(lg, lg->F, 0.0, s->K_f0, lg->i);
        return 0;
    case OBS_RELEASE: {
        double f = 1.0 - (t - lg->t0) / s->T_off;
        lg->F = lg->F_rel * (f > 0.0 ? f : 0.0);
        currents_for(lg, lg->F, 0.0, lg->obs.K_hat, lg->i);
        return 0;
    }
    case OBS_HOVER:
        ref[0] = s->z_ce; ref[1] = 0.0; ref[2] = 0.0;
        break;
    case OBS_APPROACH:
        ref[0] = lg->z_a - s->v_approach * (t - lg->t0);
        ref[1] = -s->v_approach;
        ref[2] = 0.0;
        break;
    default:   /* RISE, DESCENT */
        quintic_at(&lg->traj, t - lg->t0, ref);
    }
    lg->z_ref = ref[0];
    lg->v_ref = ref[1];
    e = lg->z - ref[0];
    *xi = lg->xi + h * e;
    a = ref[2] - lg->kp * e - lg->kd * (lg->v - ref[1]) - lg->ki * *xi;
    lg->F = lg->m_hat * (s->g + a);
    z_hat = lg->z >= 0.0 ? lg->z : 0.0;
    currents_for(lg, lg->F, z_hat, lg->obs.K_hat, lg->i);
    return 1;
}

/* add the torques -J (k_p theta + k_d omega [+ k_i int theta]) of the attitude loops through
 * the patterns; xa: the integrals' next values */
static void attitude_currents(ObserverLogic *lg, double h, double xa[3]) {
    double f = exp(-lg->k * (lg->z >= 0.0 ? lg->z : 0.0));
    double G[3];
    int a, j;
    G[0] = G_ROLL;
    G[1] = G_PITCH;
    G[2] = G_YAW;
    for (a = 0; a < 3; a++) {
        double T = -lg->J[a] * (lg->kp_a * lg->theta[a] + lg->kd_a * lg->omega[a]);
        double I_a;
        xa[a] = 0.0;
        if (lg->ki_a > 0.0) {
            xa[a] = lg->att_xi[a] + h * lg->theta[a];
            T -= lg->J[a] * lg->ki_a * xa[a];
        }
        I_a = T / (G[a] * f);
        for (j = 0; j < 12; j++) lg->i[j] += I_a * lg->P[a][j];
    }
}

/* the phase's command within the current limit; the integrator held while it saturates */
static void command(ObserverLogic *lg, double t, double h) {
    double xi = 0.0;
    double xa[3];
    int feedback = demand(lg, t, h, &xi), att = lg->s.attitude && lg->phase != OBS_IDLE;
    if (att) attitude_currents(lg, h, xa);
    lg->saturated = limit_command(lg->i, &lg->F, lg->s.i_max);
    if (feedback && !lg->saturated) lg->xi = xi;
    if (att && !lg->saturated) memcpy(lg->att_xi, xa, sizeof xa);
}

static int mode_of(const ObserverLogic *lg) {
    int ph = lg->phase;
    if (ph == OBS_IDLE || ph == OBS_RAMP || lg->hop) return LANDED;
    if (ph == OBS_RISE) return RISING;
    if (ph == OBS_HOVER) return HOVERING;
    return DESCENDING;
}

int observer_update(ObserverLogic *lg, double t, const double u_in[12], const double i_in[12],
                    int levitate, double h) {
    const ObserverSettings *s = &lg->s;
    FluxObserver *ob = &lg->obs;
    double u[12], i[12], i_prev[12];
    int j, ph, clipped[12], any_clip = 0;
    memcpy(u, u_in, sizeof u);
    memcpy(i, i_in, sizeof i);
    if (s->offset_u > 0.0 || s->offset_i > 0.0) {
        for (j = 0; j < 12; j++) {
            u[j] += lg->off_u[j];
            i[j] += lg->off_i[j];
        }
    }
    if (s->meas_err > 0.0) {
        double e[24];
        error_stream_draw(&lg->meas, e);
        for (j = 0; j < 12; j++) {
            u[j] = u[j] * (1.0 + e[j]);
            i[j] = i[j] * (1.0 + e[12 + j]);
        }
    }
    if (lg->bits) {
        double nu[12], ni[12];
        error_stream_draw(&lg->adc_u, nu);
        error_stream_draw(&lg->adc_i, ni);
        for (j = 0; j < 12; j++) {
            u[j] = obs_adc_read(u[j], lg->noise_u[j] * nu[j], lg->lsb[j], lg->bits);
            i[j] = obs_adc_read(i[j], ni[j], lg->lsb_i, lg->bits);
        }
        if (s->L_nom > 0.0) {   /* the readings at a rail (the attitude patterns hold e) */
            double top = pow(2.0, lg->bits - 1);
            any_clip = 1;
            for (j = 0; j < 12; j++)
                clipped[j] = u[j] == -top * lg->lsb[j] || u[j] == (top - 1.0) * lg->lsb[j] ||
                             i[j] == -top * lg->lsb_i || i[j] == (top - 1.0) * lg->lsb_i;
        }
    }
    if (s->T_cal > 0.0) {
        if (!lg->calibrated && lg->phase == OBS_IDLE) calibrate(lg, u, i, h);
        for (j = 0; j < 12; j++) {
            u[j] -= lg->cal[j];
            i[j] -= lg->cal[12 + j];
        }
    }
    {
        double i_flux[12], t_w = s->search_weights ? search_shift(lg) : 0.0;
        for (j = 0; j < 12; j++) i_flux[j] = s->search_Ri || j % 6 < 3 ? i[j] : 0.0;
        /* without search_Ri: B's and D's R i cancel in the sum (opposite currents), and so
         * does their reading noise */
        if (s->search_weights)
            flux_update_shifted(ob, u, i_flux, h, t_w);
        else
            flux_update(ob, u, i_flux, h);
    }
    if (s->attitude) {
        double R_att[12];
        if (s->coil_thermal) {
            coil_temperatures(lg, i, h);
            memcpy(R_att, lg->R_coil, sizeof R_att);
        } else {
            for (j = 0; j < 12; j++) R_att[j] = ob->R_hat;
        }
        att_update(&lg->att, u, i, R_att, h, any_clip ? clipped : NULL);
    }
    memcpy(i_prev, lg->i, sizeof i_prev);
    ph = lg->phase;
    if (ph == OBS_RAMP && 0.5 * s->T_hold <= t - lg->t0 && t - lg->t0 < s->T_hold) {
        for (j = 0; j < 6; j++) {
            int c = AC[j];
            lg->sums[0] += u[c] * i[c];
            lg->sums[1] += i[c] * i[c];
            lg->sums[2] += i[c] * i_prev[c];
            lg->sums[3] += i_prev[c] * i_prev[c];
        }
        if (s->coil_thermal)
            for (j = 0; j < 6; j++) {
                int c = AC[j];
                lg->th_sums[0] += lg->D[c] * (i[c] * i[c]);
                lg->th_sums[1] += lg->E * (i[c] * i[c]);
            }
    }
    lg->z = flux_z_hat(ob);
    lg->v = flux_v_hat(ob);
    if (ph == OBS_RISE && s->identify && !s->identify_mass && !lg->win_done &&
        lg->z >= s->z_lift)
        flight_window(lg, t, i, h);
    if (s->identify_mass && !lg->mw_done &&
        ((lg->mw_on && (ph == OBS_RISE || ph == OBS_HOVER)) ||
         (ph == OBS_RISE && lg->z >= s->z_lift)))
        mass_window(lg, t, i, h);
    lg->v_f += (h / s->T_v) * (lg->v - lg->v_f);
    if (s->attitude)
        att_angles_rates(&lg->att, lg->z >= 0.0 ? lg->z : 0.0, lg->k, lg->theta, lg->omega);

    if (ph == OBS_IDLE) {
        /* still: the speed within half the approach speed for t_still */
        lg->v_still += (h / s->T_v) * (lg->v - lg->v_still);
        lg->n_still = fabs(lg->v_still) < 0.5 * s->v_approach ? lg->n_still + 1 : 0;
        ob->Lambda = 0.0;
        lg->att.psi[0] = lg->att.psi[1] = 0.0;   /* resting on its face: no roll, pitch */
        for (j = 0; j < 3; j++) lg->att_xi[j] = 0.0;
        lg->z = lg->v = lg->v_f = 0.0;
        lg->win_on = lg->win_done = 0;
        lg->w3_on = 0;
        if (!lg->mw_done) {   /* K_f0 and the mass are identified once */
            lg->mw_on = 0;
            lg->mw_nb = lg->mw_ne = -1;
        }
        if (lg->n_still * h < s->t_still || !lg->calibrated) {
            /* wait */
        } else if (!lg->identified) {
            lg->phase = OBS_RAMP;
            lg->t0 = t;
            lg->t_q = -1.0;
            for (j = 0; j < 4; j++) lg->sums[j] = 0.0;
        } else if (levitate) {
            start_rise(lg, t, 0.0, 0.0);
        }
    } else if (ph == OBS_RAMP) {
        if (s->attitude) {   /* on its face until lift-off: no roll, pitch (R_hat not yet known) */
            lg->att.psi[0] = lg->att.psi[1] = 0.0;
            lg->theta[0] = lg->theta[1] = lg->omega[0] = lg->omega[1] = 0.0;
        }
        if (lg->t_q < 0.0 && 8.0 * lg->z >= s->z_lift) lg->t_q = t;
        if (lg->z >= s->z_lift) {
            identify(lg, t, h);
            lg->z = flux_z_hat(ob);
            lg->v = flux_v_hat(ob);
            if (levitate) {
                start_rise(lg, t, lg->z, lg->v);
            } else if (s->identify_mass) {   /* an identification flight to z_ce and back */
                lg->hop = 1;
                start_rise(lg, t, lg->z, lg->v);
            } else {
                lg->hop = 1;
                lg->xi = 0.0;
                start_approach(lg, t, lg->z, 0);
            }
        } else if (ramp_force(lg, t) > s->ramp_end * s->m * s->g) {
            lg->identified = 1;   /* no lift-off: keep the nominal values */
            lg->phase = OBS_IDLE;
        }
    } else if (ph == OBS_RISE) {
        if (t - lg->t0 >= lg->T_cur) {
            lg->phase = OBS_HOVER;
            lg->t0 = t;
            if (lg->mw_on && lg->mw_nb < 0) {   /* the rise's window ends in the hover */
                int d = lg->mw_d, N = (int)rint(s->T_mass / h);
                int N_s = (int)rint(s->T_settle / h);
                lg->mw_nb = lg->mw_n + (d >= N_s ? d : N_s);
                lg->mw_ne = lg->mw_nb + (2 * d >= N ? 2 * d : N);
                if (lg->mw_nb - d == lg->mw_n) lg->mw[2] = ob->Lambda;   /* end block starts */
            }
        }
    } else if (ph == OBS_HOVER) {
        if (levitate) lg->hop = 0;   /* the identification flight becomes the flight */
        if (!levitate && (!lg->hop || lg->w3_on)) {   /* (identified: back down) */
            lg->phase = OBS_DESCENT;
            lg->t0 = t;
            quintic_init(&lg->traj, s->z_ce, 0.0, s->z_approach, -s->v_approach, s->T_descent);
        } else if (s->identify && t - lg->t0 >= s->T_settle && s->identify_mass) {
            if (lg->mw_done) hover_mass(lg, i, h);
        } else if (s->identify && t - lg->t0 >= s->T_settle) {
            double i_d = d_current(i, lg->c);
            if (i_d != 0.0) {
                double K_inst = (lg->m_hat * s->g / i_d + lg->k * ob->Lambda) / 3.0;
                ob->K_hat += (h / s->T_K) * (K_inst - ob->K_hat);
            }
        }
    } else if (ph == OBS_DESCENT) {
        if (t - lg->t0 >= s->T_descent) start_approach(lg, t, s->z_approach, 1);
    } else if (ph == OBS_APPROACH) {
        if (lg->v_f > -0.5 * s->v_approach) {
            lg->n_still += 1;
        } else {
            lg->n_still = 0;
            lg->armed = 1;
        }
        if (lg->armed && lg->n_still * h >= s->t_contact) {
            double F_max = RELEASE_START * lg->m_hat * s->g;
            lg->phase = OBS_RELEASE;
            lg->t0 = t;
            lg->F_rel = lg->F <= F_max ? lg->F : F_max;
            ob->Lambda = 0.0;
            lg->z = lg->v = lg->v_f = 0.0;
        }
    } else if (ph == OBS_RELEASE) {
        if (t - lg->t0 >= s->T_off) {
            lg->phase = OBS_IDLE;
            lg->hop = 0;
        }
    }

    command(lg, t, h);
    lg->mode = mode_of(lg);
    return lg->mode;
}
