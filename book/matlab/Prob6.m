% Prob6.m  --  Mfile for Problem 6.7: runs the Simulink model Prob6_6.mdl
w = 1:1:100;                      % input frequency vector, rad/s
for i = 1:100
    clear t x x_in                % clear old values
    w_in  = w(i);                 % frequency, rad/s (Sine Wave block)
    tstop = 10*2*pi/w_in;         % 10 input cycles, s (stop time)
    dt    = tstop/1000;           % 1000 ode4 steps (fixed-step size)
    sim('Prob6_6')                % returns t, x_in, x (1001 samples each)
    x_end = x(670:1001);          % last 1/3 of the run
    AR(i) = max(x_end)/max(x_in); % amplitude ratio
end
figure(1)
plot(w,AR)
grid
xlabel('Input frequency, rad/s')
ylabel('Amplitude ratio, x/x_i_n ')
