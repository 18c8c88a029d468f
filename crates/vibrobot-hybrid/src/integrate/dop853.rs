//! Hairer's DOP853: an explicit Runge–Kutta method of order 8 with an embedded
//! 5th/3rd-order error estimator and a 7th-order continuous (dense) output.
//!
//! # Method
//!
//! DOP853 (the 8th-order Dormand–Prince formulas, with the 5th/3rd-order error
//! estimator and the dense output of Hairer & Wanner) uses 12 stages per step
//! plus a 13th evaluation `f(t + h, x_new)`, which is reused as the
//! first stage of the next step ("first same as last", FSAL): the caller hands
//! the derivative it got at the end of the previous step back to [`Dop853::step`].
//! The step is advanced with the 8th-order weights `b`.
//!
//! # Error norm
//!
//! Two embedded estimates are formed from the same stages: `err5 = sum_j e5_j k_j`
//! (5th order) and `err3 = sum_j (b_j - bhh_j) k_j` (3rd order). With the
//! per-component scale `sc_i = atol_i + rtol * max(|x_old_i|, |x_new_i|)` the
//! returned norm is
//!
//! ```text
//! E5 = sum_i (err5_i / sc_i)^2,   E3 = sum_i (err3_i / sc_i)^2,
//! err = |h| * E5 / sqrt(N * (E5 + 0.01 * E3)),
//! ```
//!
//! i.e. an RMS norm of `h * err5` corrected by `err5 / hypot(err5, 0.1 err3)`.
//! For small `h` it behaves like `h^8`, which is why the step-size controller
//! ([`next_step_size`]) uses the exponent `-1/8`. A step is acceptable when
//! `err <= 1`.
//!
//! # Dense output
//!
//! After an accepted step, [`Dop853::prepare_dense`] spends three more `f`
//! evaluations (nodes `c = 0.1, 0.2, 7/9`) and builds seven vector coefficients
//! `F_0..F_6`; with `θ = (s - t) / h` the interpolant is
//!
//! ```text
//! x(s) = x_old + θ (F0 + (1-θ) (F1 + θ (F2 + (1-θ) (F3 + θ (F4 + (1-θ) (F5 + θ F6))))))
//! ```
//!
//! where `F0 = Δx`, `F1 = h f_old - Δx`, `F2 = 2 Δx - h (f_new + f_old)` and
//! `F3..F6 = h * D · K`. It matches `x_old`, `x_new`, `f_old` and `f_new` at the
//! ends (Hermite conditions) and is accurate to 7th order inside the step.
//!
//! # Sources
//!
//! * E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary Differential
//!   Equations I: Nonstiff Problems*, 2nd ed., Springer 1993, §II.5 (the
//!   DOP853 pair and its error estimator) and §II.6 (dense output); Hairer's
//!   Fortran code `dop853.f`.
//! * The coefficient tables below are transcribed digit for digit from SciPy's
//!   `scipy/integrate/_ivp/dop853_coefficients.py` (checked against SciPy 1.17.1),
//!   and the error norm and the dense-output construction follow SciPy's
//!   `scipy/integrate/_ivp/rk.py` (`DOP853._estimate_error_norm`,
//!   `DOP853._dense_output_impl`, `Dop853DenseOutput`); [`initial_step`]
//!   follows `select_initial_step` in `scipy/integrate/_ivp/common.py`.
//!
//! Everything works on fixed-size arrays `[f64; N]`; nothing allocates.

/// DOP853 coefficient tables (SciPy `dop853_coefficients.py`), stored as sparse
/// rows `(column, value)` so that structural zeros cost nothing.
#[allow(clippy::excessive_precision)]
mod coeffs {
    /// Nodes `c_i` of all 16 stages (12 step stages, `c_12 = 1` for the FSAL stage, 3 dense stages).
    pub const C: [f64; 16] = [
        0.0,
        0.526001519587677318785587544488e-01,
        0.789002279381515978178381316732e-01,
        0.118350341907227396726757197510,
        0.281649658092772603273242802490,
        0.333333333333333333333333333333,
        0.25,
        0.307692307692307692307692307692,
        0.651282051282051282051282051282,
        0.6,
        0.857142857142857142857142857142,
        1.0,
        1.0,
        0.1,
        0.2,
        0.777777777777777777777777777778,
    ];
    /// Row 1 of the Runge–Kutta matrix (sparse: `(j, a_1j)`).
    pub const A1: [(usize, f64); 1] = [(0, 5.26001519587677318785587544488e-2)];
    /// Row 2 of the Runge–Kutta matrix (sparse: `(j, a_2j)`).
    pub const A2: [(usize, f64); 2] = [
        (0, 1.97250569845378994544595329183e-2),
        (1, 5.91751709536136983633785987549e-2),
    ];
    /// Row 3 of the Runge–Kutta matrix (sparse: `(j, a_3j)`).
    pub const A3: [(usize, f64); 2] = [
        (0, 2.95875854768068491816892993775e-2),
        (2, 8.87627564304205475450678981324e-2),
    ];
    /// Row 4 of the Runge–Kutta matrix (sparse: `(j, a_4j)`).
    pub const A4: [(usize, f64); 3] = [
        (0, 2.41365134159266685502369798665e-1),
        (2, -8.84549479328286085344864962717e-1),
        (3, 9.24834003261792003115737966543e-1),
    ];
    /// Row 5 of the Runge–Kutta matrix (sparse: `(j, a_5j)`).
    pub const A5: [(usize, f64); 3] = [
        (0, 3.7037037037037037037037037037e-2),
        (3, 1.70828608729473871279604482173e-1),
        (4, 1.25467687566822425016691814123e-1),
    ];
    /// Row 6 of the Runge–Kutta matrix (sparse: `(j, a_6j)`).
    pub const A6: [(usize, f64); 4] = [
        (0, 3.7109375e-2),
        (3, 1.70252211019544039314978060272e-1),
        (4, 6.02165389804559606850219397283e-2),
        (5, -1.7578125e-2),
    ];
    /// Row 7 of the Runge–Kutta matrix (sparse: `(j, a_7j)`).
    pub const A7: [(usize, f64); 5] = [
        (0, 3.70920001185047927108779319836e-2),
        (3, 1.70383925712239993810214054705e-1),
        (4, 1.07262030446373284651809199168e-1),
        (5, -1.53194377486244017527936158236e-2),
        (6, 8.27378916381402288758473766002e-3),
    ];
    /// Row 8 of the Runge–Kutta matrix (sparse: `(j, a_8j)`).
    pub const A8: [(usize, f64); 6] = [
        (0, 6.24110958716075717114429577812e-1),
        (3, -3.36089262944694129406857109825),
        (4, -8.68219346841726006818189891453e-1),
        (5, 2.75920996994467083049415600797e1),
        (6, 2.01540675504778934086186788979e1),
        (7, -4.34898841810699588477366255144e1),
    ];
    /// Row 9 of the Runge–Kutta matrix (sparse: `(j, a_9j)`).
    pub const A9: [(usize, f64); 7] = [
        (0, 4.77662536438264365890433908527e-1),
        (3, -2.48811461997166764192642586468),
        (4, -5.90290826836842996371446475743e-1),
        (5, 2.12300514481811942347288949897e1),
        (6, 1.52792336328824235832596922938e1),
        (7, -3.32882109689848629194453265587e1),
        (8, -2.03312017085086261358222928593e-2),
    ];
    /// Row 10 of the Runge–Kutta matrix (sparse: `(j, a_10j)`).
    pub const A10: [(usize, f64); 8] = [
        (0, -9.3714243008598732571704021658e-1),
        (3, 5.18637242884406370830023853209),
        (4, 1.09143734899672957818500254654),
        (5, -8.14978701074692612513997267357),
        (6, -1.85200656599969598641566180701e1),
        (7, 2.27394870993505042818970056734e1),
        (8, 2.49360555267965238987089396762),
        (9, -3.0467644718982195003823669022),
    ];
    /// Row 11 of the Runge–Kutta matrix (sparse: `(j, a_11j)`).
    pub const A11: [(usize, f64); 9] = [
        (0, 2.27331014751653820792359768449),
        (3, -1.05344954667372501984066689879e1),
        (4, -2.00087205822486249909675718444),
        (5, -1.79589318631187989172765950534e1),
        (6, 2.79488845294199600508499808837e1),
        (7, -2.85899827713502369474065508674),
        (8, -8.87285693353062954433549289258),
        (9, 1.23605671757943030647266201528e1),
        (10, 6.43392746015763530355970484046e-1),
    ];
    /// Weights `b_j` of the 8th-order solution (row 12 of scipy's `A`).
    pub const B: [(usize, f64); 8] = [
        (0, 5.42937341165687622380535766363e-2),
        (5, 4.45031289275240888144113950566),
        (6, 1.89151789931450038304281599044),
        (7, -5.8012039600105847814672114227),
        (8, 3.1116436695781989440891606237e-1),
        (9, -1.52160949662516078556178806805e-1),
        (10, 2.01365400804030348374776537501e-1),
        (11, 4.47106157277725905176885569043e-2),
    ];
    /// Row 13 of the Runge–Kutta matrix (sparse: `(j, a_13j)`).
    pub const A13: [(usize, f64); 8] = [
        (0, 5.61675022830479523392909219681e-2),
        (6, 2.53500210216624811088794765333e-1),
        (7, -2.46239037470802489917441475441e-1),
        (8, -1.24191423263816360469010140626e-1),
        (9, 1.5329179827876569731206322685e-1),
        (10, 8.20105229563468988491666602057e-3),
        (11, 7.56789766054569976138603589584e-3),
        (12, -8.298e-3),
    ];
    /// Row 14 of the Runge–Kutta matrix (sparse: `(j, a_14j)`).
    pub const A14: [(usize, f64); 8] = [
        (0, 3.18346481635021405060768473261e-2),
        (5, 2.83009096723667755288322961402e-2),
        (6, 5.35419883074385676223797384372e-2),
        (7, -5.49237485713909884646569340306e-2),
        (10, -1.08347328697249322858509316994e-4),
        (11, 3.82571090835658412954920192323e-4),
        (12, -3.40465008687404560802977114492e-4),
        (13, 1.41312443674632500278074618366e-1),
    ];
    /// Row 15 of the Runge–Kutta matrix (sparse: `(j, a_15j)`).
    pub const A15: [(usize, f64); 8] = [
        (0, -4.28896301583791923408573538692e-1),
        (5, -4.69762141536116384314449447206),
        (6, 7.68342119606259904184240953878),
        (7, 4.06898981839711007970213554331),
        (8, 3.56727187455281109270669543021e-1),
        (12, -1.39902416515901462129418009734e-3),
        (13, 2.9475147891527723389556272149),
        (14, -9.15095847217987001081870187138),
    ];
    /// Weights of the 3rd-order embedded solution (`E3 = b - bhh`, nonzero `bhh`).
    pub const BHH: [(usize, f64); 3] = [
        (0, 0.244094488188976377952755905512),
        (8, 0.733846688281611857341361741547),
        (11, 0.220588235294117647058823529412e-1),
    ];
    /// Coefficients of the 5th-order error estimate `err5 = sum_j e5_j k_j`.
    pub const E5: [(usize, f64); 8] = [
        (0, 0.1312004499419488073250102996e-1),
        (5, -0.1225156446376204440720569753e1),
        (6, -0.4957589496572501915214079952),
        (7, 0.1664377182454986536961530415e1),
        (8, -0.3503288487499736816886487290),
        (9, 0.3341791187130174790297318841),
        (10, 0.8192320648511571246570742613e-1),
        (11, -0.2235530786388629525884427845e-1),
    ];
    /// Row 0 of the dense-output matrix `D` (coefficient `F_3 = h * D0 . K`).
    pub const D0: [(usize, f64); 12] = [
        (0, -0.84289382761090128651353491142e1),
        (5, 0.56671495351937776962531783590),
        (6, -0.30689499459498916912797304727e1),
        (7, 0.23846676565120698287728149680e1),
        (8, 0.21170345824450282767155149946e1),
        (9, -0.87139158377797299206789907490),
        (10, 0.22404374302607882758541771650e1),
        (11, 0.63157877876946881815570249290),
        (12, -0.88990336451333310820698117400e-1),
        (13, 0.18148505520854727256656404962e2),
        (14, -0.91946323924783554000451984436e1),
        (15, -0.44360363875948939664310572000e1),
    ];
    /// Row 1 of the dense-output matrix `D` (coefficient `F_4 = h * D1 . K`).
    pub const D1: [(usize, f64); 12] = [
        (0, 0.10427508642579134603413151009e2),
        (5, 0.24228349177525818288430175319e3),
        (6, 0.16520045171727028198505394887e3),
        (7, -0.37454675472269020279518312152e3),
        (8, -0.22113666853125306036270938578e2),
        (9, 0.77334326684722638389603898808e1),
        (10, -0.30674084731089398182061213626e2),
        (11, -0.93321305264302278729567221706e1),
        (12, 0.15697238121770843886131091075e2),
        (13, -0.31139403219565177677282850411e2),
        (14, -0.93529243588444783865713862664e1),
        (15, 0.35816841486394083752465898540e2),
    ];
    /// Row 2 of the dense-output matrix `D` (coefficient `F_5 = h * D2 . K`).
    pub const D2: [(usize, f64); 12] = [
        (0, 0.19985053242002433820987653617e2),
        (5, -0.38703730874935176555105901742e3),
        (6, -0.18917813819516756882830838328e3),
        (7, 0.52780815920542364900561016686e3),
        (8, -0.11573902539959630126141871134e2),
        (9, 0.68812326946963000169666922661e1),
        (10, -0.10006050966910838403183860980e1),
        (11, 0.77771377980534432092869265740),
        (12, -0.27782057523535084065932004339e1),
        (13, -0.60196695231264120758267380846e2),
        (14, 0.84320405506677161018159903784e2),
        (15, 0.11992291136182789328035130030e2),
    ];
    /// Row 3 of the dense-output matrix `D` (coefficient `F_6 = h * D3 . K`).
    pub const D3: [(usize, f64); 12] = [
        (0, -0.25693933462703749003312586129e2),
        (5, -0.15418974869023643374053993627e3),
        (6, -0.23152937917604549567536039109e3),
        (7, 0.35763911791061412378285349910e3),
        (8, 0.93405324183624310003907691704e2),
        (9, -0.37458323136451633156875139351e2),
        (10, 0.10409964950896230045147246184e3),
        (11, 0.29840293426660503123344363579e2),
        (12, -0.43533456590011143754432175058e2),
        (13, 0.96324553959188282948394950600e2),
        (14, -0.39177261675615439165231486172e2),
        (15, -0.14972683625798562581422125276e3),
    ];
}

use coeffs::*;

/// Safety factor of the step-size controller: the new step aims at `0.9` of
/// the step the asymptotic error model predicts for `err = 1`.
const SAFETY: f64 = 0.9;
/// Smallest factor by which one step-size update may shrink the step (`0.2`).
const MIN_FACTOR: f64 = 0.2;
/// Largest factor by which one step-size update may grow the step (`10`).
const MAX_FACTOR: f64 = 10.0;

/// Error tolerances: per-component scale = `atol[i] + rtol * max(|x_old[i]|, |x_new[i]|)`.
///
/// The scale must be positive for every component (so `atol[i] > 0`, or the
/// component must stay away from zero when `atol[i] == 0`).
#[derive(Clone, Copy, Debug)]
pub struct Tolerance<const N: usize> {
    /// Relative tolerance (the same for all components).
    pub rtol: f64,
    /// Absolute tolerance, one per component.
    pub atol: [f64; N],
}

/// Workspace for one integration; no heap allocation anywhere.
///
/// It holds the 16 stage derivatives, the data of the last attempted step, and
/// the dense-output coefficients of the last *prepared* step. The dense data
/// are kept separately, so further (e.g. rejected) step attempts do not
/// disturb an already prepared interpolant.
#[derive(Clone, Debug)]
pub struct Dop853<const N: usize> {
    /// Stage derivatives `k_0..k_15` (`k_12 = f(t + h, x_new)`, `k_13..k_15`: dense stages).
    k: [[f64; N]; 16],
    /// Start time of the last attempted step.
    t: f64,
    /// Size of the last attempted step.
    h: f64,
    /// Start state of the last attempted step.
    x_old: [f64; N],
    /// Candidate end state of the last attempted step.
    x_new: [f64; N],
    /// Whether `step` has been called at all (guards `prepare_dense`).
    has_step: bool,
    /// Start time of the prepared dense step.
    dense_t: f64,
    /// Size of the prepared dense step.
    dense_h: f64,
    /// Start state of the prepared dense step.
    dense_x0: [f64; N],
    /// Dense-output coefficients `F_0..F_6`.
    dense_f: [[f64; N]; 7],
}

impl<const N: usize> Default for Dop853<N> {
    fn default() -> Self {
        Self::new()
    }
}

/// `out = sum_j a_j k_j` over a sparse coefficient row.
#[inline(always)]
fn combine<const N: usize, const M: usize>(
    k: &[[f64; N]; 16],
    row: &[(usize, f64); M],
    out: &mut [f64; N],
) {
    for (i, o) in out.iter_mut().enumerate() {
        let mut acc = 0.0;
        for &(j, a) in row {
            acc += a * k[j][i];
        }
        *o = acc;
    }
}

impl<const N: usize> Dop853<N> {
    /// A fresh workspace (all zeros; `span()` is `(0, 0)` until a step is prepared).
    pub fn new() -> Self {
        Self {
            k: [[0.0; N]; 16],
            t: 0.0,
            h: 0.0,
            x_old: [0.0; N],
            x_new: [0.0; N],
            has_step: false,
            dense_t: 0.0,
            dense_h: 0.0,
            dense_x0: [0.0; N],
            dense_f: [[0.0; N]; 7],
        }
    }

    /// Evaluates stage `s`: `k_s = f(t + c_s h, x + h sum_j a_sj k_j)`.
    #[inline(always)]
    fn stage<F: FnMut(f64, &[f64; N], &mut [f64; N]), const M: usize>(
        &mut self,
        f: &mut F,
        s: usize,
        row: &[(usize, f64); M],
        t: f64,
        x: &[f64; N],
        h: f64,
    ) {
        let mut y = [0.0; N];
        combine(&self.k, row, &mut y);
        for (yi, &xi) in y.iter_mut().zip(x) {
            *yi = xi + h * *yi;
        }
        f(t + C[s] * h, &y, &mut self.k[s]);
    }

    /// Attempt a step of size `h` (h > 0) from (t, x) where dx = f(t, x) is supplied by the caller
    /// (first-same-as-last: the caller passes the derivative it got at the end of the previous step).
    /// `f(t, &x, &mut dxdt)` evaluates the vector field. Writes the candidate end state to `x_new`
    /// and f(t + h, x_new) to `dx_new`. Returns the scaled error norm (scipy/Hairer DOP853 norm,
    /// RMS over components); the step is acceptable when it is <= 1.
    /// The workspace remembers this attempt so that `prepare_dense` can follow an accepted step.
    ///
    /// Costs 12 evaluations of `f`. A NaN in the state or the derivative yields a
    /// NaN norm, which compares false with `<= 1` (so the step is rejected).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn step<F: FnMut(f64, &[f64; N], &mut [f64; N])>(
        &mut self,
        f: &mut F,
        t: f64,
        x: &[f64; N],
        dx: &[f64; N],
        h: f64,
        tol: &Tolerance<N>,
        x_new: &mut [f64; N],
        dx_new: &mut [f64; N],
    ) -> f64 {
        self.k[0] = *dx;
        self.stage(f, 1, &A1, t, x, h);
        self.stage(f, 2, &A2, t, x, h);
        self.stage(f, 3, &A3, t, x, h);
        self.stage(f, 4, &A4, t, x, h);
        self.stage(f, 5, &A5, t, x, h);
        self.stage(f, 6, &A6, t, x, h);
        self.stage(f, 7, &A7, t, x, h);
        self.stage(f, 8, &A8, t, x, h);
        self.stage(f, 9, &A9, t, x, h);
        self.stage(f, 10, &A10, t, x, h);
        self.stage(f, 11, &A11, t, x, h);

        // 8th-order solution.
        let mut bk = [0.0; N];
        combine(&self.k, &B, &mut bk);
        for i in 0..N {
            x_new[i] = x[i] + h * bk[i];
        }
        f(t + h, x_new, dx_new);
        self.k[12] = *dx_new;

        // Embedded 5th- and 3rd-order error estimates (Hairer's err / err2).
        let mut err5 = [0.0; N];
        let mut bhh = [0.0; N];
        combine(&self.k, &E5, &mut err5);
        combine(&self.k, &BHH, &mut bhh);
        let mut e5_sq = 0.0;
        let mut e3_sq = 0.0;
        for i in 0..N {
            let sc = tol.atol[i] + tol.rtol * x[i].abs().max(x_new[i].abs());
            let e5 = err5[i] / sc;
            let e3 = (bk[i] - bhh[i]) / sc;
            e5_sq += e5 * e5;
            e3_sq += e3 * e3;
        }

        self.t = t;
        self.h = h;
        self.x_old = *x;
        self.x_new = *x_new;
        self.has_step = true;

        // `denom == 0` implies `e5_sq == 0`; this also covers `0.01 * e3_sq`
        // underflowing to zero for states near the subnormal range, where
        // SciPy's formula would give 0/0 (Hairer's `dop853.f` guards it too).
        let denom = e5_sq + 0.01 * e3_sq;
        if denom == 0.0 {
            return 0.0;
        }
        h.abs() * e5_sq / (denom * N as f64).sqrt()
    }

    /// After an accepted `step`, build the dense-output polynomial for `[t, t+h]` (3 extra f evaluations).
    ///
    /// Uses the stages of the most recent `step` call, so call it before the
    /// next attempt. The prepared interpolant stays valid until the next
    /// `prepare_dense`.
    #[inline]
    pub fn prepare_dense<F: FnMut(f64, &[f64; N], &mut [f64; N])>(&mut self, f: &mut F) {
        debug_assert!(self.has_step, "prepare_dense called before any step");
        let (t, h) = (self.t, self.h);
        let x = self.x_old;
        self.stage(f, 13, &A13, t, &x, h);
        self.stage(f, 14, &A14, t, &x, h);
        self.stage(f, 15, &A15, t, &x, h);

        let mut d = [[0.0; N]; 4];
        combine(&self.k, &D0, &mut d[0]);
        combine(&self.k, &D1, &mut d[1]);
        combine(&self.k, &D2, &mut d[2]);
        combine(&self.k, &D3, &mut d[3]);
        let fc = &mut self.dense_f;
        for i in 0..N {
            let dy = self.x_new[i] - x[i];
            fc[0][i] = dy;
            fc[1][i] = h * self.k[0][i] - dy;
            fc[2][i] = 2.0 * dy - h * (self.k[12][i] + self.k[0][i]);
            fc[3][i] = h * d[0][i];
            fc[4][i] = h * d[1][i];
            fc[5][i] = h * d[2][i];
            fc[6][i] = h * d[3][i];
        }
        self.dense_t = t;
        self.dense_h = h;
        self.dense_x0 = x;
    }

    /// Dense output at time `s` in `[t, t+h]` of the last prepared step (7th order). Writes all components.
    ///
    /// Outside `[t, t + h]` the polynomial is extrapolated (accuracy degrades quickly).
    #[inline]
    pub fn dense(&self, s: f64, out: &mut [f64; N]) {
        let th = (s - self.dense_t) / self.dense_h;
        let th1 = 1.0 - th;
        let fc = &self.dense_f;
        for i in 0..N {
            let p = fc[5][i] + th * fc[6][i];
            let p = fc[4][i] + th1 * p;
            let p = fc[3][i] + th * p;
            let p = fc[2][i] + th1 * p;
            let p = fc[1][i] + th * p;
            let p = fc[0][i] + th1 * p;
            out[i] = self.dense_x0[i] + th * p;
        }
    }

    /// Time derivative of the dense polynomial at `s` (for callers that want dx/dt cheaply).
    ///
    /// It equals `f` at both ends of the step up to round-off and is accurate to
    /// 6th order inside.
    #[inline]
    pub fn dense_derivative(&self, s: f64, out: &mut [f64; N]) {
        let th = (s - self.dense_t) / self.dense_h;
        let th1 = 1.0 - th;
        let fc = &self.dense_f;
        for i in 0..N {
            // Forward-mode differentiation of the nested form in `dense` (w.r.t. θ).
            let p = fc[5][i] + th * fc[6][i];
            let dp = fc[6][i];
            let (p, dp) = (fc[4][i] + th1 * p, th1 * dp - p);
            let (p, dp) = (fc[3][i] + th * p, th * dp + p);
            let (p, dp) = (fc[2][i] + th1 * p, th1 * dp - p);
            let (p, dp) = (fc[1][i] + th * p, th * dp + p);
            let (p, dp) = (fc[0][i] + th1 * p, th1 * dp - p);
            out[i] = (p + th * dp) / self.dense_h;
        }
    }

    /// Start and end time of the last prepared step.
    #[inline]
    pub fn span(&self) -> (f64, f64) {
        (self.dense_t, self.dense_t + self.dense_h)
    }
}

/// Proposed next step size after a step with error norm `err` (accepted or not): the standard
/// controller h * clamp(0.9 * err^(-1/8), 0.2, 10) — shrink on rejection (but not below 0.2x),
/// and never grow more than 10x.
///
/// Constants: safety factor `0.9`, exponent `-1/8` (the error norm scales like
/// `h^8`), minimum factor `0.2`, maximum factor `10` (SciPy's `SAFETY`,
/// `MIN_FACTOR`, `MAX_FACTOR`). `err == 0` gives the maximum growth `10x`; a NaN
/// `err` (failed step) gives the maximum shrink `0.2x`. SciPy additionally caps
/// the factor at 1 right after a rejection; that policy is left to the caller.
#[inline]
pub fn next_step_size(h: f64, err: f64) -> f64 {
    if err.is_nan() {
        return h * MIN_FACTOR;
    }
    // err^(1/8) by three square roots (cheaper and more accurate than powf).
    let root8 = err.sqrt().sqrt().sqrt();
    h * (SAFETY / root8).clamp(MIN_FACTOR, MAX_FACTOR)
}

/// RMS norm of `v[i] / scale[i]`.
#[inline]
fn rms<const N: usize>(v: &[f64; N], scale: &[f64; N]) -> f64 {
    let mut s = 0.0;
    for i in 0..N {
        let q = v[i] / scale[i];
        s += q * q;
    }
    (s / N as f64).sqrt()
}

/// Initial step size guess (Hairer's algorithm, as scipy's `select_initial_step` with order 8).
///
/// With `sc_i = atol_i + rtol |x_i|`, `d0 = ‖x/sc‖`, `d1 = ‖dx/sc‖` (RMS norms):
/// `h0 = 0.01 d0/d1` (or `1e-6` if either is below `1e-5`), capped at `h_max`;
/// one explicit Euler probe gives `d2 = ‖(f(t+h0, x+h0 dx) - dx)/sc‖ / h0`;
/// `h1 = (0.01 / max(d1, d2))^(1/8)` (or `max(1e-6, 1e-3 h0)` if both are
/// `<= 1e-15`); the result is `min(100 h0, h1, h_max)`. The exponent `1/8` is
/// SciPy's `1/(error_estimator_order + 1)` with estimator order 7, i.e.
/// Hairer's `IORD = 8`. Costs one evaluation of `f`. `h_max` plays the role of
/// both SciPy's `max_step` and the interval length; `h_max <= 0` returns 0 and
/// `N == 0` returns `h_max`.
pub fn initial_step<const N: usize, F: FnMut(f64, &[f64; N], &mut [f64; N])>(
    f: &mut F,
    t: f64,
    x: &[f64; N],
    dx: &[f64; N],
    tol: &Tolerance<N>,
    h_max: f64,
) -> f64 {
    if h_max <= 0.0 {
        return 0.0;
    }
    if N == 0 {
        return h_max;
    }
    let mut scale = [0.0; N];
    for i in 0..N {
        scale[i] = tol.atol[i] + x[i].abs() * tol.rtol;
    }
    let d0 = rms(x, &scale);
    let d1 = rms(dx, &scale);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let h0 = h0.min(h_max);
    let mut x1 = [0.0; N];
    for i in 0..N {
        x1[i] = x[i] + h0 * dx[i];
    }
    let mut f1 = [0.0; N];
    f(t + h0, &x1, &mut f1);
    for i in 0..N {
        f1[i] -= dx[i];
    }
    let d2 = rms(&f1, &scale) / h0;
    let h1 = if d1 <= 1e-15 && d2 <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        crate::math::pow(0.01 / d1.max(d2), 1.0 / 8.0)
    };
    (100.0 * h0).min(h1).min(h_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator x'' = -x as (x, v).
    fn osc(_t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
        dx[0] = x[1];
        dx[1] = -x[0];
    }

    /// Exact oscillator solution with x(0) = 1, v(0) = 0.
    fn osc_exact(t: f64) -> [f64; 2] {
        [t.cos(), -t.sin()]
    }

    fn max_abs_diff<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max)
    }

    /// The small adaptive loop: step, accept if err <= 1, next_step_size.
    /// Returns (end state, accepted steps, rejected steps).
    fn integrate<const N: usize, F: FnMut(f64, &[f64; N], &mut [f64; N])>(
        f: &mut F,
        t0: f64,
        x0: [f64; N],
        t_end: f64,
        tol: &Tolerance<N>,
    ) -> ([f64; N], usize, usize) {
        let mut w = Dop853::<N>::new();
        let (mut t, mut x) = (t0, x0);
        let mut dx = [0.0; N];
        f(t, &x, &mut dx);
        let mut h = initial_step(f, t, &x, &dx, tol, t_end - t0);
        let (mut acc, mut rej) = (0, 0);
        let (mut xn, mut dxn) = ([0.0; N], [0.0; N]);
        while t < t_end {
            let last = t + h >= t_end;
            let h_try = if last { t_end - t } else { h };
            let err = w.step(f, t, &x, &dx, h_try, tol, &mut xn, &mut dxn);
            if err <= 1.0 {
                t = if last { t_end } else { t + h_try };
                x = xn;
                dx = dxn;
                acc += 1;
            } else {
                rej += 1;
            }
            h = next_step_size(h_try, err);
            assert!(acc + rej < 1_000_000, "runaway integration");
        }
        (x, acc, rej)
    }

    /// Fixed-step integration with `n` steps over [t0, t1].
    fn fixed<const N: usize, F: FnMut(f64, &[f64; N], &mut [f64; N])>(
        f: &mut F,
        t0: f64,
        x0: [f64; N],
        t1: f64,
        n: usize,
    ) -> [f64; N] {
        let tol = Tolerance {
            rtol: 1.0,
            atol: [1.0; N],
        };
        let mut w = Dop853::<N>::new();
        let h = (t1 - t0) / n as f64;
        let mut x = x0;
        let mut dx = [0.0; N];
        f(t0, &x, &mut dx);
        let (mut xn, mut dxn) = ([0.0; N], [0.0; N]);
        for i in 0..n {
            w.step(f, t0 + i as f64 * h, &x, &dx, h, &tol, &mut xn, &mut dxn);
            x = xn;
            dx = dxn;
        }
        x
    }

    /// Transcription checks on the tables (exact identities of the DOP853 tableau).
    #[test]
    fn coefficient_identities() {
        fn row_sum<const M: usize>(r: &[(usize, f64); M]) -> (f64, f64) {
            let s: f64 = r.iter().map(|&(_, a)| a).sum();
            let m: f64 = r.iter().map(|&(_, a)| a.abs()).sum();
            (s, m)
        }
        // Row-sum condition sum_j a_sj = c_s (Hairer–Nørsett–Wanner (II.1.9)).
        let rows: [(usize, (f64, f64)); 15] = [
            (1, row_sum(&A1)),
            (2, row_sum(&A2)),
            (3, row_sum(&A3)),
            (4, row_sum(&A4)),
            (5, row_sum(&A5)),
            (6, row_sum(&A6)),
            (7, row_sum(&A7)),
            (8, row_sum(&A8)),
            (9, row_sum(&A9)),
            (10, row_sum(&A10)),
            (11, row_sum(&A11)),
            (12, row_sum(&B)),
            (13, row_sum(&A13)),
            (14, row_sum(&A14)),
            (15, row_sum(&A15)),
        ];
        for (s, (sum, mag)) in rows {
            assert!(
                (sum - C[s]).abs() <= 4e-16 * mag.max(1.0),
                "row {s}: sum {sum} vs c {}",
                C[s]
            );
        }
        // Quadrature conditions of order 8: sum_j b_j c_j^(q-1) = 1/q, q = 1..8.
        for q in 1..=8 {
            let s: f64 = B.iter().map(|&(j, b)| b * C[j].powi(q - 1)).sum();
            assert!((s - 1.0 / q as f64).abs() < 1e-14, "q = {q}: {s}");
        }
        // Linear-stability conditions b^T A^(k-1) c = 1/(k+1)!, k = 1..7 (order 8
        // stability polynomial), using a dense copy of A.
        let mut a = [[0.0; 12]; 12];
        macro_rules! put {
            ($s:expr, $r:expr) => {
                for &(j, v) in $r.iter() {
                    a[$s][j] = v;
                }
            };
        }
        put!(1, A1);
        put!(2, A2);
        put!(3, A3);
        put!(4, A4);
        put!(5, A5);
        put!(6, A6);
        put!(7, A7);
        put!(8, A8);
        put!(9, A9);
        put!(10, A10);
        put!(11, A11);
        let mut v: [f64; 12] = core::array::from_fn(|i| C[i]);
        let mut fact = 2.0;
        for k in 1..=7 {
            let s: f64 = B.iter().map(|&(j, b)| b * v[j]).sum();
            assert!(
                (s - 1.0 / fact).abs() < 1e-14,
                "k = {k}: {s} vs {}",
                1.0 / fact
            );
            fact *= (k + 2) as f64;
            let mut nv = [0.0; 12];
            for (i, nvi) in nv.iter_mut().enumerate() {
                *nvi = (0..12).map(|j| a[i][j] * v[j]).sum();
            }
            v = nv;
        }
        // Embedded weights: the 3rd-order weights sum to 1, E5 sums to 0.
        let bhh: f64 = BHH.iter().map(|&(_, b)| b).sum();
        assert!((bhh - 1.0).abs() < 1e-15);
        let e5: f64 = E5.iter().map(|&(_, e)| e).sum();
        assert!(e5.abs() < 1e-15, "sum e5 = {e5}");
    }

    /// Bit-level cross-check against SciPy 1.17.1 `DOP853` on a nonlinear,
    /// non-autonomous problem. Reference numbers produced with
    /// `DOP853(fun, 0.3, [2, 0], 10.3, first_step=0.4, rtol=1e-3, atol=1e-6)`,
    /// one `step()`, `_estimate_error_norm`, `dense_output()`, and
    /// `select_initial_step(..., order=7, rtol=1e-6, atol=1e-9)`.
    #[test]
    fn matches_scipy_reference() {
        let mut f = |t: f64, y: &[f64; 2], d: &mut [f64; 2]| {
            d[0] = y[1];
            d[1] = (1.0 - y[0] * y[0]) * y[1] - y[0] + 0.5 * t.cos();
        };
        let (t0, x0, h) = (0.3, [2.0, 0.0], 0.4);
        let mut dx = [0.0; 2];
        f(t0, &x0, &mut dx);
        let tol = Tolerance {
            rtol: 1e-3,
            atol: [1e-6; 2],
        };
        let mut w = Dop853::<2>::new();
        let (mut xn, mut dxn) = ([0.0; 2], [0.0; 2]);
        let err = w.step(&mut f, t0, &x0, &dx, h, &tol, &mut xn, &mut dxn);
        let y_ref = [1.9135991484423969, -0.36867741395556125];
        let f_ref = [-0.36867741395556125, -0.5498097665978121];
        let err_ref = 0.00803124622670715;
        let dxy = max_abs_diff(&xn, &y_ref);
        let dfy = max_abs_diff(&dxn, &f_ref);
        println!("scipy: |y - y_ref| = {dxy:.1e}, |f - f_ref| = {dfy:.1e}, err {err} vs {err_ref}");
        // Agreement to a few ulps (summation order differs from NumPy's dot).
        assert!(dxy < 1e-14 && dfy < 1e-14);
        // err5 = E5·K is a cancelling sum (|err5| ~ 1e-4 |K|) fed by stages whose
        // inputs carry coefficients up to ~43, so ulp-level differences in K show
        // up at ~1e-10 relative in the norm.
        assert!((err / err_ref - 1.0).abs() < 1e-9);
        w.prepare_dense(&mut f);
        let dense_ref = [
            (0.1, [1.9988280658504423, -0.057487692479869325]),
            (0.37, [1.9854776002890018, -0.18329034207291864]),
            (0.5, [1.9746631320941874, -0.23154817245070108]),
            (0.81, [1.9399490917775575, -0.3236613889310944]),
        ];
        for (th, r) in dense_ref {
            let mut y = [0.0; 2];
            w.dense(t0 + th * h, &mut y);
            let d = max_abs_diff(&y, &r);
            println!("scipy dense θ = {th}: diff {d:.1e}");
            assert!(d < 1e-15);
        }
        let tol = Tolerance {
            rtol: 1e-6,
            atol: [1e-9; 2],
        };
        let h0 = initial_step(&mut f, t0, &x0, &dx, &tol, 10.0);
        println!("initial_step {h0} vs scipy 0.0006565587601422774");
        assert!((h0 / 0.0006565587601422774 - 1.0).abs() < 1e-13);
        assert_eq!(initial_step(&mut f, t0, &x0, &dx, &tol, 1e-4), 1e-4);
    }

    /// Test 1: adaptive integration of the oscillator to t = 10.
    #[test]
    fn oscillator_adaptive() {
        let mut f = osc;
        let exact = osc_exact(10.0);
        let tol10 = Tolerance {
            rtol: 1e-10,
            atol: [1e-12; 2],
        };
        let (x10, a10, r10) = integrate(&mut f, 0.0, [1.0, 0.0], 10.0, &tol10);
        let e10 = max_abs_diff(&x10, &exact);
        let tol12 = Tolerance {
            rtol: 1e-12,
            atol: [1e-14; 2],
        };
        let (x12, a12, r12) = integrate(&mut f, 0.0, [1.0, 0.0], 10.0, &tol12);
        let e12 = max_abs_diff(&x12, &exact);
        println!("oscillator rtol 1e-10: err {e10:.2e} ({a10} acc, {r10} rej)");
        println!("oscillator rtol 1e-12: err {e12:.2e} ({a12} acc, {r12} rej)");
        // Expected: global error below 1e-8 at rtol 1e-10 (brief), and roughly
        // proportional to the tolerance: at least 10x smaller for 100x tighter rtol.
        assert!(e10 < 1e-8);
        assert!(e12 < e10 / 10.0 && e12 < 1e-10);
    }

    /// Test 2: order check with fixed steps on [0, 1]; ratio ≈ 2^8 = 256.
    /// (h = 1, 1/2, 1/4: errors ~1e-7..1e-12, far above round-off; at h = 1/8 the
    /// error is already ~3e-15.)
    #[test]
    fn oscillator_order_fixed_steps() {
        let mut f = osc;
        let exact = osc_exact(1.0);
        let mut errs = [0.0; 3];
        for (e, n) in errs.iter_mut().zip([1, 2, 4]) {
            *e = max_abs_diff(&fixed(&mut f, 0.0, [1.0, 0.0], 1.0, n), &exact);
        }
        let r1 = errs[0] / errs[1];
        let r2 = errs[1] / errs[2];
        println!(
            "fixed h = 1, 1/2, 1/4: errors {:.3e}, {:.3e}, {:.3e}; ratios {r1:.1}, {r2:.1}",
            errs[0], errs[1], errs[2]
        );
        assert!((150.0..400.0).contains(&r1), "ratio {r1}");
        assert!((150.0..400.0).contains(&r2), "ratio {r2}");
    }

    /// Order check on a nonlinear, non-autonomous problem (forced Van der Pol),
    /// which exercises all elementary differentials, not just those of linear
    /// problems. Reference: the same method with 64x smaller steps.
    #[test]
    fn nonlinear_order_fixed_steps() {
        let mut f = |t: f64, y: &[f64; 2], d: &mut [f64; 2]| {
            d[0] = y[1];
            d[1] = (1.0 - y[0] * y[0]) * y[1] - y[0] + 0.5 * t.cos();
        };
        let reference = fixed(&mut f, 0.0, [2.0, 0.0], 2.0, 1280);
        let e1 = max_abs_diff(&fixed(&mut f, 0.0, [2.0, 0.0], 2.0, 10), &reference);
        let e2 = max_abs_diff(&fixed(&mut f, 0.0, [2.0, 0.0], 2.0, 20), &reference);
        let r = e1 / e2;
        println!("van der Pol h = 0.2, 0.1: errors {e1:.3e}, {e2:.3e}; ratio {r:.1}");
        assert!((150.0..400.0).contains(&r), "ratio {r}");
    }

    /// Test 3: dense output on the oscillator after one accepted step of h = 0.5.
    #[test]
    fn dense_output_oscillator() {
        let mut f = osc;
        let tol = Tolerance {
            rtol: 1e-6,
            atol: [1e-8; 2],
        };
        // Returns (max dense error inside, max derivative error inside).
        let mut run = |t0: f64, h: f64| -> (f64, f64) {
            let x0 = osc_exact(t0);
            let mut dx = [0.0; 2];
            f(t0, &x0, &mut dx);
            let mut w = Dop853::<2>::new();
            let (mut xn, mut dxn) = ([0.0; 2], [0.0; 2]);
            let err = w.step(&mut f, t0, &x0, &dx, h, &tol, &mut xn, &mut dxn);
            assert!(err <= 1.0, "step not accepted: err {err}");
            w.prepare_dense(&mut f);
            assert_eq!(w.span(), (t0, t0 + h));
            let mut y = [0.0; 2];
            let mut dy = [0.0; 2];
            // Ends: the interpolant reproduces x and x_new, and f at both ends.
            w.dense(t0, &mut y);
            assert!(max_abs_diff(&y, &x0) < 1e-14);
            w.dense(t0 + h, &mut y);
            assert!(max_abs_diff(&y, &xn) < 1e-14);
            w.dense_derivative(t0, &mut dy);
            let d0 = max_abs_diff(&dy, &dx);
            w.dense_derivative(t0 + h, &mut dy);
            let d1 = max_abs_diff(&dy, &dxn);
            assert!(d0 < 1e-10 && d1 < 1e-10, "end derivatives {d0:e} {d1:e}");
            let (mut ex, mut ed) = (0.0f64, 0.0f64);
            for k in 1..=11 {
                let s = t0 + h * k as f64 / 12.0;
                w.dense(s, &mut y);
                ex = ex.max(max_abs_diff(&y, &osc_exact(s)));
                w.dense_derivative(s, &mut dy);
                let mut exact_d = [0.0; 2];
                osc(s, &osc_exact(s), &mut exact_d);
                ed = ed.max(max_abs_diff(&dy, &exact_d));
            }
            println!(
                "dense h = {h}: max err {ex:.2e}, deriv err {ed:.2e}, end deriv {d0:.1e}/{d1:.1e}"
            );
            (ex, ed)
        };
        let (e1, d1) = run(0.3, 0.5);
        let (e2, d2) = run(0.3, 0.25);
        let (e3, _) = run(0.3, 0.125);
        println!(
            "dense ratios: value {:.1}, {:.1}; derivative {:.1}",
            e1 / e2,
            e2 / e3,
            d1 / d2
        );
        // Expected: < 1e-7 inside for h = 0.5 (brief); local error of a 7th-order
        // interpolant is O(h^8), so halving h gives a ratio near 2^8 = 256
        // (accepting 2^7..2^9); the derivative loses one order (about 2^7).
        assert!(e1 < 1e-7);
        assert!((128.0..512.0).contains(&(e1 / e2)), "ratio {}", e1 / e2);
        assert!((64.0..512.0).contains(&(d1 / d2)), "ratio {}", d1 / d2);
        assert!(d1 < 1e-6);
    }

    /// Polynomial exactness: for x' = p(t) the step is exact for deg p <= 7 (order 8)
    /// and the dense output is exact for deg p <= 6 (order 7).
    #[test]
    fn polynomial_exactness() {
        for deg in 0..=7i32 {
            let mut f =
                |t: f64, _x: &[f64; 1], d: &mut [f64; 1]| d[0] = (deg + 1) as f64 * t.powi(deg);
            let (t0, h) = (0.2f64, 0.7);
            let x0 = [t0.powi(deg + 1)];
            let mut dx = [0.0];
            f(t0, &x0, &mut dx);
            let tol = Tolerance {
                rtol: 1e-6,
                atol: [1e-6],
            };
            let mut w = Dop853::<1>::new();
            let (mut xn, mut dxn) = ([0.0], [0.0]);
            w.step(&mut f, t0, &x0, &dx, h, &tol, &mut xn, &mut dxn);
            assert!((xn[0] - (t0 + h).powi(deg + 1)).abs() < 1e-14, "deg {deg}");
            if deg <= 6 {
                w.prepare_dense(&mut f);
                for k in 0..=10 {
                    let s = t0 + h * k as f64 / 10.0;
                    let mut y = [0.0];
                    w.dense(s, &mut y);
                    assert!((y[0] - s.powi(deg + 1)).abs() < 1e-14, "deg {deg} s {s}");
                }
            }
        }
    }

    /// Test 4: x'' + 0.1 x' + 4 x = sin(3t), x(0) = 1, x'(0) = 0, at rtol 1e-11.
    ///
    /// Closed form: particular solution x_p = P cos 3t + Q sin 3t with
    /// (4 - 9) x_p + 0.1 x_p' = sin 3t, i.e. -5P + 0.3Q = 0 and -5Q - 0.3P = 1,
    /// so Q = -1/5.018 and P = 0.06 Q. Homogeneous roots r = -0.05 ± iω,
    /// ω = sqrt(4 - 0.05²): x_h = e^{-0.05t} (C1 cos ωt + C2 sin ωt) with
    /// C1 = 1 - P and C2 = (0 - 3Q + 0.05 C1) / ω from the initial conditions.
    #[test]
    fn forced_damped_oscillator() {
        let q = -1.0 / 5.018;
        let p = 0.06 * q;
        let om = (4.0f64 - 0.0025).sqrt();
        let c1 = 1.0 - p;
        let c2 = (-3.0 * q + 0.05 * c1) / om;
        let exact = |t: f64| -> [f64; 2] {
            let e = (-0.05 * t).exp();
            let (s, c) = (om * t).sin_cos();
            let x = e * (c1 * c + c2 * s) + p * (3.0 * t).cos() + q * (3.0 * t).sin();
            let v = e * (-0.05 * (c1 * c + c2 * s) + om * (c2 * c - c1 * s))
                - 3.0 * p * (3.0 * t).sin()
                + 3.0 * q * (3.0 * t).cos();
            [x, v]
        };
        let mut f = |t: f64, y: &[f64; 2], d: &mut [f64; 2]| {
            d[0] = y[1];
            d[1] = (3.0 * t).sin() - 0.1 * y[1] - 4.0 * y[0];
        };
        // The closed form satisfies the initial conditions and the ODE
        // (central differences of v, residual ~1e-8 from the difference quotient).
        assert!(max_abs_diff(&exact(0.0), &[1.0, 0.0]) < 1e-15);
        for t in [0.7, 5.0, 13.1] {
            let dh = 1e-4;
            let acc = (exact(t + dh)[1] - exact(t - dh)[1]) / (2.0 * dh);
            let mut d = [0.0; 2];
            f(t, &exact(t), &mut d);
            assert!((acc - d[1]).abs() < 1e-7, "residual at {t}");
            let vel = (exact(t + dh)[0] - exact(t - dh)[0]) / (2.0 * dh);
            assert!((vel - d[0]).abs() < 1e-7);
        }
        let tol = Tolerance {
            rtol: 1e-11,
            atol: [1e-13; 2],
        };
        let (x, acc, rej) = integrate(&mut f, 0.0, [1.0, 0.0], 20.0, &tol);
        let e = max_abs_diff(&x, &exact(20.0));
        println!("forced damped oscillator t = 20: err {e:.2e} ({acc} acc, {rej} rej)");
        assert!(e < 1e-9);
    }

    /// Test 5: the error norm is ~1 at the tolerance edge, >> 1 for a huge step
    /// and << 1 for a tiny one.
    #[test]
    fn error_norm_edge() {
        let mut f = osc;
        let tol = Tolerance {
            rtol: 1e-8,
            atol: [1e-10; 2],
        };
        let x0 = [1.0, 0.0];
        let mut dx = [0.0; 2];
        f(0.0, &x0, &mut dx);
        let mut w = Dop853::<2>::new();
        let (mut xn, mut dxn) = ([0.0; 2], [0.0; 2]);
        let mut err_at = |h: f64| w.step(&mut f, 0.0, &x0, &dx, h, &tol, &mut xn, &mut dxn);
        let e_small = err_at(0.05);
        // err ∝ h^8, so h_edge = 0.05 * e_small^(-1/8) should give err ≈ 1.
        let h_edge = 0.05 * e_small.powf(-1.0 / 8.0);
        let e_edge = err_at(h_edge);
        let e_huge = err_at(5.0);
        let e_tiny = err_at(1e-3);
        println!(
            "err(0.05) = {e_small:.2e}, h_edge = {h_edge:.4}, err(h_edge) = {e_edge:.3}, \
             err(5) = {e_huge:.2e}, err(1e-3) = {e_tiny:.2e}"
        );
        assert!((0.5..2.0).contains(&e_edge), "edge err {e_edge}");
        assert!(e_huge > 1e3);
        assert!(e_tiny < 1e-6);
        // The controller's proposal 0.9 * h_edge from h = 0.05 would be 11.9x, so it is capped at 10x.
        assert_eq!(next_step_size(0.05, e_small), 0.5);
        // From just below the edge it proposes 0.9 of the edge step.
        let h_near = 0.5 * h_edge;
        let e_near = err_at(h_near);
        let h_next = next_step_size(h_near, e_near);
        println!(
            "from h = {h_near:.4}: err {e_near:.3e}, proposal {h_next:.4} (0.9 h_edge = {:.4})",
            0.9 * h_edge
        );
        assert!((h_next / (0.9 * h_edge) - 1.0).abs() < 0.05);
    }

    /// Controller limits: 0.9 err^(-1/8) clamped to [0.2, 10].
    #[test]
    fn next_step_size_limits() {
        assert_eq!(next_step_size(1.0, 0.0), 10.0);
        assert_eq!(next_step_size(1.0, 1e-300), 10.0);
        assert_eq!(next_step_size(2.0, 1e30), 0.4);
        assert_eq!(next_step_size(2.0, f64::INFINITY), 0.4);
        assert_eq!(next_step_size(2.0, f64::NAN), 0.4);
        assert!((next_step_size(1.0, 1.0) - 0.9).abs() < 1e-15);
        // err = 2^-8 gives 0.9 * 2 = 1.8.
        assert!((next_step_size(1.0, 1.0 / 256.0) - 1.8).abs() < 1e-15);
        // err = 256 gives 0.9 / 2 = 0.45.
        assert!((next_step_size(1.0, 256.0) - 0.45).abs() < 1e-15);
    }

    /// A prepared interpolant survives later (rejected) step attempts.
    #[test]
    fn dense_survives_rejected_attempt() {
        let mut f = osc;
        let tol = Tolerance {
            rtol: 1e-8,
            atol: [1e-10; 2],
        };
        let x0 = [1.0, 0.0];
        let mut dx = [0.0; 2];
        f(0.0, &x0, &mut dx);
        let mut w = Dop853::<2>::default();
        let (mut xn, mut dxn) = ([0.0; 2], [0.0; 2]);
        assert!(w.step(&mut f, 0.0, &x0, &dx, 0.2, &tol, &mut xn, &mut dxn) <= 1.0);
        w.prepare_dense(&mut f);
        let mut before = [0.0; 2];
        w.dense(0.13, &mut before);
        let (x1, dx1) = (xn, dxn);
        assert!(w.step(&mut f, 0.2, &x1, &dx1, 4.0, &tol, &mut xn, &mut dxn) > 1.0);
        let mut after = [0.0; 2];
        w.dense(0.13, &mut after);
        assert_eq!(before, after);
        assert_eq!(w.span(), (0.0, 0.2));
        assert!(max_abs_diff(&after, &osc_exact(0.13)) < 1e-10);
    }

    /// Regression: tiny states where `0.01 * e3_sq` underflows must give a
    /// finite norm (0/0 would be NaN and reject every step forever).
    #[test]
    fn error_norm_near_underflow() {
        let mut f = |_t: f64, y: &[f64; 2], d: &mut [f64; 2]| {
            d[0] = y[1];
            d[1] = -0.1 * y[1] - 4.0 * y[0];
        };
        let tol = Tolerance {
            rtol: 1e-10,
            atol: [1e-12; 2],
        };
        let mut w = Dop853::<2>::new();
        let (mut xn, mut dxn) = ([0.0; 2], [0.0; 2]);
        let mut scale = 1e-150;
        while scale > 1e-300 {
            let x = [-2.1633072974535352 * scale, -1.1416179210011057 * scale];
            let mut dx = [0.0; 2];
            f(0.0, &x, &mut dx);
            let err = w.step(&mut f, 0.0, &x, &dx, 1e-3, &tol, &mut xn, &mut dxn);
            assert!(err.is_finite() && err <= 1.0, "scale {scale:e}: err {err}");
            scale *= 0.1;
        }
    }
}
