% run_Prob23.m  --  Problem 6.23: the quarter car over the bump, run with lsim
m1 = 250; m2 = 35; k1 = 15000; b = 1500; k2 = 150000;
A = [0 1 0 0; -k1/m1 -b/m1 k1/m1 b/m1; 0 0 0 1; k1/m2 b/m2 -(k1+k2)/m2 -b/m2];
B = [0; 0; 0; k2/m2];  C = [1 0 -1 0; 0 1 0 -1];  D = [0; 0];
t = 0:1e-4:2;
zin = zeros(size(t));  zin(1:149) = 0.1;     % the bump: 0.1 m for 0.0149 s
sysd = c2d(ss(A, B, C, D), 1e-4, 'zoh');     % zero-order hold, stated
y = lsim(sysd, zin, t, zeros(4, 1));         % y(:,1) travel, y(:,2) rel. vel.
