% run_Prob22.m  --  Problem 6.22: sets the parameters and the SSR matrices of the
% locomotive and two cars and runs the model: here with lsim, as the Simulink model
% is lost (in Simulink, sim('Prob6_22') would take the place of the last lines)
m1 = 120000; m2 = 80000; m3 = 80000;   % locomotive and cars, kg
k = 2e6; b = 3e4;                      % coupler stiffness N/m and damping N*s/m
br = 1500;                             % rolling resistance of each vehicle, N*s/m
Fa = 1.1e5;                            % tractive force, N: 3*br*24.44 m/s, 2 digits
A = [0 1 0 0 0 0;
     -k/m1 -(b+br)/m1 k/m1 b/m1 0 0;
     0 0 0 1 0 0;
     k/m2 b/m2 -2*k/m2 -(2*b+br)/m2 k/m2 b/m2;
     0 0 0 0 0 1;
     0 0 k/m3 b/m3 -k/m3 -(b+br)/m3];  % x = [z1; v1; z2; v2; z3; v3]
B = [0; 1/m1; 0; 0; 0; 0];
C = [0 1 0 0 0 0; 1 0 -1 0 0 0];       % y1 = v1 speed, y2 = z1 - z2 coupler stretch
D = [0; 0];
t = 0:0.1:600;                         % s; lsim is exact at any spacing here
u = Fa*ones(size(t));                  % Step block: Fa from t = 0
sysd = c2d(ss(A, B, C, D), 0.1, 'zoh');  % zero-order hold, stated
y = lsim(sysd, u, t, zeros(6, 1));     % from rest
plot(t, y(:,1))
xlabel('Time, s'), ylabel('Locomotive speed, m/s')
fprintf('final speed %.4f m/s = %.3f mph\n', y(end,1), y(end,1)*3600/1609.344)
