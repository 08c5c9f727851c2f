/* One run of samples k..kb in one brick: the body of march_tmpl.h's loop, included twice
 * there with VR_SAMPLE_RUN set to the clamping or the interior sampler (no include guard). */
        for (; k <= kb; k++) {
            float kf = (float)k, u[3];
            u[0] = s.uo[0] + kf * s.ud[0];
            u[1] = s.uo[1] + kf * s.ud[1];
            u[2] = s.uo[2] + kf * s.ud[2];
            float v = VR_SAMPLE_RUN(g, u[0], u[1], u[2]);
            float x = (v - tlo) * scale;
            if (!(x > 0)) x = 0;
            if (x > top) x = top;
            int i = (int)x;
            if (i > VR_TAB_N - 2) i = VR_TAB_N - 2;
            float f = x - (float)i;
            const float *e0 = tab + 4 * i, *e1 = e0 + 4;
            float al = e0[3] + (e1[3] - e0[3]) * f;
            if (!(al > 0)) continue;
            float c0 = e0[0] + (e1[0] - e0[0]) * f;
            float c1 = e0[1] + (e1[1] - e0[1]) * f;
            float c2 = e0[2] + (e1[2] - e0[2]) * f;
            if (VR_SHADE(j)) {
                float gr[3];
                VR_GRAD(g, u, gr);
                double n[3] = { gr[0], gr[1], gr[2] }, lf[3];
                double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                for (int a = 0; a < 3; a++) n[a] = l > 1e-12 ? n[a] / l : 0.0;
                vr_light(j, n, lf);
                c0 *= (float)lf[0];
                c1 *= (float)lf[1];
                c2 *= (float)lf[2];
            }
            float w = 1.0f - A;
            C0 += w * c0;
            C1 += w * c1;
            C2 += w * c2;
            A += w * al;
            if (A >= ert) {
                st->terminated++;
                looked -= kb - k;
                goto done;
            }
        }
