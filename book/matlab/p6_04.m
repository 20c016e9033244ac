sysG = tf(1,[2 5 200]);      % create sysG transfer function G(s)
t = 0:0.001:5;               % time vector
Fa = zeros(size(t));         % zero vector for input force Fa(t)
Fa(1:51) = 8;                % Input pulse Fa(t) = 8 N for 0 < t <= 0.05 s
[z,t] = lsim(sysG,Fa,t);     % simulate system response using lsim.m
plot(t,z)
