A = [0 1; -34 -2];           % SSR A matrix
B = [0; 2.5];                % SSR B matrix
C = [1 0];                   % SSR C matrix
D = 0;                       % SSR D matrix (null)
sys = ss(A,B,C,D);           % create sys as SSR
t = 0:0.001:6;               % time vector
u = 0.6*ones(size(t));       % input vector, step u(t) = 0.6U(t)
x0 = [2; -1.5];              % initial state vector x(0)
[y,t] = lsim(sys,u,t,x0);    % simulate system response using lsim.m
plot(t,y)
