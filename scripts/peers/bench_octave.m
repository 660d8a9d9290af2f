% Peer timings in GNU Octave's control package for `cargo xtask bench-compare`: the
% problems of our criterion benches, read from the same JSON files
% (xtask/src/bench_compare/problems.rs), timed in-process with tic/toc loops.
%
% Run by the xtask as
%   LQG_BENCH_PROBLEMS=DIR LQG_BENCH_OUT=FILE.json octave-cli --no-gui --norc -q bench_octave.m
% Writes {"versions": {...}, "results": [{"id", "peer", "what", "median_s", "spread_s",
% "repeats", "loops"} or {"id", "peer", "what", "skipped"}]}; spread_s is the median
% absolute deviation scaled by 1.4826 (as criterion's), per call. Needs Octave >= 7
% (jsondecode, jsonencode).
1;

function r = measure(id, what, f, target, repeats, max_total)
  f();                                % warm-up
  tic; f(); one = toc;
  loops = max(1, floor(target / max(one, 1e-9)));
  per_rep = one * loops;
  if per_rep * repeats > max_total
    repeats = max(3, floor(max_total / per_rep));
  end
  t = zeros(repeats, 1);
  for i = 1:repeats
    tic;
    for j = 1:loops
      f();
    end
    t(i) = toc / loops;
  end
  r = struct('id', id, 'peer', 'octave', 'what', what, 'median_s', median(t), ...
             'spread_s', 1.4826 * median(abs(t - median(t))), 'repeats', repeats, ...
             'loops', loops);
  fprintf(stderr, '  %-36s octave          %12.3e s\n', id, median(t));
end

function r = attempt(id, what, f, target, repeats, max_total)
  try
    r = measure(id, what, f, target, repeats, max_total);
  catch err
    r = struct('id', id, 'peer', 'octave', 'what', what, 'skipped', ...
               strrep(err.message, char(10), ' '));
    fprintf(stderr, '  %-36s octave          skipped: %s\n', id, r.skipped);
  end
end

function xbar = lqg_steps(xbar, y, nr, F, G, C, M, L, k)
  for j = 1:k
    xhat = xbar + M * (y - C * xbar);
    u = nr - L * xhat;
    xbar = F * xhat + G * u;
  end
end

function y = lsim_outputs(sys, u, t, z0)
  % With an output argument lsim returns the response instead of plotting it.
  [y, ~, ~] = lsim(sys, u, t, z0);
end

dir_ = getenv('LQG_BENCH_PROBLEMS');
out = getenv('LQG_BENCH_OUT');
quick = ~isempty(getenv('LQG_BENCH_QUICK'));
if quick
  reps = 3; budget = 0.3;
else
  reps = 9; budget = 2.0;
end
pkg load control;
P = jsondecode(fileread(fullfile(dir_, 'paper.json')));
res = {};

E = P.expm_input;
res{end+1} = attempt('expm/5x5', 'expm', @() expm(E), 0.05, reps, budget);
sysc = ss(P.continuous.a, P.continuous.b, P.continuous.c, P.continuous.d);
dt = P.dt;
res{end+1} = attempt('c2d/paper', 'c2d(ss, h) (zoh)', @() c2d(sysc, dt), 0.05, reps, budget);
F = P.discrete.f; G = P.discrete.g; C = P.discrete.c; Q = P.lqr.q; R = P.lqr.r;
res{end+1} = attempt('dare/paper', 'dare (SLICOT SB02OD inside)', @() dare(F, G, Q, R), 0.05, reps, budget);
res{end+1} = attempt('dlqr/paper', 'dlqr', @() dlqr(F, G, Q, R), 0.05, reps, budget);
Gn = P.kalman.g; Qn = P.kalman.q; Rn = P.kalman.r;
res{end+1} = attempt('dlqe/paper', 'dlqe', @() dlqe(F, Gn, C, Qn, Rn), 0.05, reps, budget);

% One LQG step, timed as a loop of steps (the state carries over as in our bench).
% u = N r - K xhat with N = N_u + K N_x (lqg-control's Lqg::step).
L = P.controller.l; M = P.controller.m; ff = P.controller.feedforward;
y = P.step.y(:); r = P.step.r(:);
nr = ff * r;
k = 2000;
res{end+1} = attempt('lqg_step/paper', 'one step in an Octave loop', ...
                     @() lqg_steps(zeros(rows(F), 1), y, nr, F, G, C, M, L, k), ...
                     0.05, reps, budget);
if isfield(res{end}, 'median_s')
  res{end}.median_s = res{end}.median_s / k;
  res{end}.spread_s = res{end}.spread_s / k;
end

% The closed loop with noise (see closed_loop in bench_peers.py): lsim of [x; xbar].
S = P.sim;
N = S.horizon;
n = rows(F); p = rows(C);
I = eye(n); Mc = M * C; GL = G * L;
Acl = [F - GL * Mc, -GL * (I - Mc); F * Mc - GL * Mc, (F - GL) * (I - Mc)];
Bcl = [-GL * M, I, G * ff; F * M - GL * M, zeros(n), G * ff];
Ccl = [C, zeros(p, n); -L * Mc, -L * (I - Mc)];
Dcl = [eye(p), zeros(p, n), zeros(p, columns(ff)); -L * M, zeros(rows(L), n), ff];
syscl = ss(Acl, Bcl, Ccl, Dcl, dt);
Lv = chol(S.process, 'lower'); Lw = chol(S.measurement, 'lower');
rr = repmat(S.reference(:)', N, 1);
t = (0:N-1)' * dt;
z0 = [S.x0(:); zeros(n, 1)];
noise = @() [randn(N, p) * Lw', randn(N, n) * Lv', rr];
res{end+1} = attempt('sim/paper_servo_100', 'noise + lsim of the closed loop', ...
                     @() lsim_outputs(syscl, noise(), t, z0), 0.05, reps, budget);

for nn = [16, 64, 256]
  Rp = jsondecode(fileread(fullfile(dir_, sprintf('random_n%d.json', nn))));
  A = Rp.a; B = Rp.b; Qr = Rp.q; Rr = Rp.r;
  res{end+1} = attempt(sprintf('dare/random_n%d', nn), 'dare (SLICOT SB02OD inside)', ...
                       @() dare(A, B, Qr, Rr), 0.05, min(reps, 5), max(budget, 1.5));
end

ctrl = pkg('list', 'control');
versions = struct('octave', version(), 'octave_control', ctrl{1}.version);
fid = fopen(out, 'w');
fputs(fid, jsonencode(struct('versions', versions, 'results', {res})));
fclose(fid);
