A = [-20 -100; 25 -62.5]; B = [100; 62.5]; C = [0 1]; D = 0;
sys = ss(A,B,C,D);             % state-space model, x = [I_L; e_C]
t = 0:0.001:2;                 % time vector, s
u = 0.5*sin(10*t);             % e_in(t), V
x0 = [0; 0.25];                % no current, capacitor at 0.25 V
[y,t] = lsim(sys,u,t,x0);      % simulate
plot(t,y)
