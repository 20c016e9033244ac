sys = tf([0.02 0],[0.02 1]);   % G(s) = 0.02s/(0.02s + 1)
t = 0:1e-4:0.2;                % time vector, s
u = min(1500*t.^2, 2.4);       % e_in(t), V
y = lsim(sys,u,t);             % simulate from rest
plot(t,u,t,y)
